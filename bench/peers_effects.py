#!/usr/bin/env python3
"""Writes the peers' decks and our plain-sphere files for each case, runs
them, and compares the curves (run by bench/peers-effects.sh).

Each case is one protocol of stages, each straining axes at a true strain
per step (`fix deform ... trate`, our `strain_per_step`) until σ_zz or the
mean stress crosses a threshold, tested every 100 steps (the decks loop over
`run 100`; our `sample_every = 100`). Stresses include the kinetic part
(`compute pressure thermo_temp`; ours contact + kinetic).

Per stage it prints the steps each code took, Z at the stage end, and the
max relative difference of σ_zz over the records the two runs share, at the
same step counted from the stage's start; records where the peer's |σ_zz|
is below 10 % of its largest value in the case are left out (a gas, or a
packing unloaded to nothing, has no scale to be relative to)."""
import argparse, math, os, re, subprocess, sys, time

DT = 7.435510932052605e-9
HOOKE = dict(normal="hooke", kn=1000.0, kt=500.0, gamma_n=3.72884761730072e6, mu=0.3)
# Hertz with about the Hooke contacts' stiffness at the overlaps of ~1 MPa
# (k_n sqrt(δ R_eff) ≈ 1000 N/m at δ ≈ 7e-7 m, R_eff ≈ 6.7e-6 m), and the
# damping per effective mass scaled likewise (LAMMPS multiplies both by sqrt(δR)).
HERTZ = dict(normal="hertz", kn=4.5e8, kt=2.25e8, gamma_n=1.7e12, mu=0.3)
MU_R = 0.1
K_COH = 1e6

# Stages: (name, axes strained, true strain per step, measure, ">=" or "<=", threshold Pa).
LOAD_UNLOAD = [
    ("load", "z", -1e-5, "zz", ">=", 3e6),
    ("unload", "z", 1e-5, "zz", "<=", 1e6),
    ("reload", "z", -1e-5, "zz", ">=", 4e6),
]
# The same cycle at the shared benchmark's quasi-static rate (1e-6 per step),
# where the two peers agree to 0.4 % (shared/bench/dem-peers/RESULTS.md).
LOAD_UNLOAD_SLOW = [(n, a, r / 10, m, op, pa) for n, a, r, m, op, pa in LOAD_UNLOAD]
ISO_OEDO = [
    ("isotropic", "xyz", -1e-5, "mean", ">=", 1e5),
    ("oedometric", "z", -1e-6, "zz", ">=", 1e6),
]
MAX_STEPS = 200000

CASES = [
    # name, start, stages, law, effects, peers
    ("base load-unload", "dense_N1000.data", LOAD_UNLOAD, HOOKE, {}, ["lammps", "liggghts"]),
    ("base load-unload slow", "dense_N1000.data", LOAD_UNLOAD_SLOW, HOOKE, {}, ["lammps", "liggghts"]),
    ("base iso-oedometric", "gas_N1000.data", ISO_OEDO, HOOKE, {}, ["lammps", "liggghts"]),
    ("rolling cdt", "dense_N1000.data", LOAD_UNLOAD, HOOKE, {"rolling_cdt": MU_R}, ["liggghts"]),
    ("cohesion sjkr", "dense_N1000.data", LOAD_UNLOAD, HOOKE, {"cohesion_sjkr": K_COH}, ["liggghts"]),
    ("hertz", "dense_N1000.data", LOAD_UNLOAD, HERTZ, {}, ["lammps"]),
]


def slug(name):
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def stage_commands(stages):
    """The stages as deck commands: a deform fix and a loop of 100-step runs."""
    out = []
    for name, axes, rate, measure, op, pa in stages:
        trate = rate / DT
        out.append(f"fix d all deform 1 {' '.join(f'{a} trate {trate!r}' for a in axes)} remap x")
        out.append(f"variable n_{name} loop {MAX_STEPS // 100}")
        out.append(f"label {name}")
        # Each run re-initialises the deform fix from the current box, so the
        # true strain compounds across runs; `pre no` would keep the first
        # run's start lengths and snap the box back every 100 steps.
        out.append("run 100 post no")
        out.append(f'if "${{s_{measure}}} {op} {pa!r}" then "jump SELF {name}_end"')
        out.append(f"next n_{name}")
        out.append(f"jump SELF {name}")
        out.append(f"label {name}_end")
        out.append(f'print "stage_end {name} ${{st}}"')
        out.append("unfix d")
    return "\n".join(out)


COMMON = """units si
boundary p p p
newton off
atom_modify map array
neighbor 2.68e-6 bin
neigh_modify delay 0 every 1 check yes
"""

OUTPUT = """timestep {dt!r}
compute Z all contact/atom
compute Zavg all reduce ave c_Z
compute pv all pressure thermo_temp
variable s_zz equal c_pv[3]
variable s_mean equal (c_pv[1]+c_pv[2]+c_pv[3])/3
variable st equal step
thermo_style custom step c_pv[1] c_pv[2] c_pv[3] c_Zavg vol
thermo_modify norm no lost ignore
thermo 100
fix 1 all nve/sphere
"""


def lammps_deck(data, stages, law):
    style = "gran/hooke/history" if law["normal"] == "hooke" else "gran/hertz/history"
    return (
        COMMON
        + "atom_style sphere\ncomm_modify vel yes\n"
        + f"read_data {data}\n"
        + f"pair_style {style} {law['kn']!r} {law['kt']!r} {law['gamma_n']!r} 0.0 {law['mu']!r} 0\n"
        + "pair_coeff * *\n"
        + OUTPUT.format(dt=DT)
        + stage_commands(stages)
        + "\n"
    )


def liggghts_deck(data, stages, law, effects):
    models = "hooke/stiffness tangential history"
    props = [
        ("kn", law["kn"]),
        ("kt", law["kt"]),
        ("gamman", law["gamma_n"]),
        ("gammat", 0.0),
        ("coefficientFriction", law["mu"]),
    ]
    # LIGGGHTS takes the models in this order: normal, tangential, cohesion, rolling.
    if "cohesion_sjkr" in effects:
        models += " cohesion sjkr"
        props.append(("cohesionEnergyDensity", effects["cohesion_sjkr"]))
    if "rolling_cdt" in effects:
        models += " rolling_friction cdt"
        props.append(("coefficientRollingFriction", effects["rolling_cdt"]))
    fixes = "".join(
        f"fix m{k} all property/global {name} peratomtypepair 1 {value!r}\n"
        for k, (name, value) in enumerate(props)
    )
    return (
        COMMON
        + "atom_style granular\ncommunicate single vel yes\n"
        + f"read_data {data}\n"
        + fixes
        + f"pair_style gran model {models} tangential_damping off absolute_damping off limitForce off\n"
        + "pair_coeff * *\n"
        + OUTPUT.format(dt=DT)
        + stage_commands(stages)
        + "\n"
    )


def sphere_file(data, stages, law, effects):
    """Our plain-sphere file for the same test (config/README.md documents the keys)."""
    lines = [f'data_file = "{data}"', "", "[model]"]
    lines += [f'normal = "{law["normal"]}"']
    lines += [f"{k} = {law[k]!r}" for k in ("kn", "kt", "gamma_n", "mu")]
    lines += [f"dt = {DT!r}", "skin = 2.68e-6"]
    if "rolling_cdt" in effects:
        lines += ["[model.effects.rolling_cdt]", f"mu_r = {effects['rolling_cdt']!r}"]
    if "cohesion_sjkr" in effects:
        lines += ["[model.effects.cohesion_sjkr]", f"energy_density = {effects['cohesion_sjkr']!r}"]
    lines += ["", "[protocol]", "sample_every = 100"]
    for name, axes, rate, measure, op, pa in stages:
        drive = f"{{ strain_per_step = {rate!r} }}"
        axes_list = ", ".join(drive if a in axes else '"fixed"' for a in "xyz")
        cond = "stress_at_least" if op == ">=" else "stress_at_most"
        lines += [
            "[[protocol.stages]]",
            f'name = "{name}"',
            f"axes = [{axes_list}]",
            f'until = [{{ {cond} = {{ measure = "{measure}", pa = {pa!r} }} }}]',
            f"max_steps = {MAX_STEPS}",
            "quasi_static = false",
        ]
    return "\n".join(lines) + "\n"


def read_peer_log(path, stages):
    """Records {step: (σ_zz, Z)} and the stage-end steps from a peer's log."""
    records, ends = {}, {}
    for line in open(path):
        f = line.split()
        if len(f) == 3 and f[0] == "stage_end":
            ends[f[1]] = int(float(f[2]))
            continue
        if len(f) == 6:
            try:
                step, pxx, pyy, pzz, z, vol = (float(x) for x in f)
            except ValueError:
                continue
            # A run's first line repeats the previous run's last step as
            # recomputed at its set-up (after the last box remap, and with
            # contact/atom not yet current): the first line of a step counts.
            records.setdefault(int(step), (pzz, z))
    return records, ends


def read_ours(path):
    import csv
    records, ends = {}, {}
    with open(path) as f:
        for row in csv.DictReader(f):
            step = int(row["step"])
            records[step] = (float(row["sigma_zz_pa"]), float(row["coordination"]))
            ends[row["stage"]] = step
    return records, ends


def by_stage(records, ends, stages, start=0):
    """Per stage: {steps since the stage's start: (σ_zz, Z)}."""
    out = {}
    for name, *_ in stages:
        end = ends.get(name)
        if end is None:
            break
        out[name] = {s - start: v for s, v in records.items() if start < s <= end}
        start = end
    return out


def compare(ours, peer, stages):
    floor = 0.1 * max(abs(v[0]) for v in peer[0].values())
    a, b = by_stage(*ours, stages), by_stage(*peer, stages)
    rows = []
    for name, *_ in stages:
        if name not in a or name not in b:
            rows.append((name, None, None, None, None, None))
            continue
        common = [s for s in a[name] if s in b[name] and abs(b[name][s][0]) >= floor]
        worst = max((abs(a[name][s][0] / b[name][s][0] - 1) for s in common), default=float("nan"))
        end_a, end_b = max(a[name]), max(b[name])
        rows.append((name, end_a, end_b, worst, a[name][end_a][1], b[name][end_b][1]))
    return rows


def run(cmd, log, reuse):
    if reuse and os.path.exists(log):
        return 0.0
    started = time.time()
    with open(log, "w") as out:
        code = subprocess.call(cmd, stdout=out, stderr=subprocess.STDOUT)
    if code != 0:
        sys.exit(f"{' '.join(cmd)} failed ({code}); see {log}")
    return time.time() - started


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", required=True)
    ap.add_argument("--smectite", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--only", default=None, help="run the cases whose name contains this")
    ap.add_argument("--reuse", action="store_true", help="compare the runs already in WORK")
    args = ap.parse_args()
    os.chdir(args.work)
    table = []
    for name, data, stages, law, effects, peers in CASES:
        if args.only and args.only not in name:
            continue
        tag = slug(name)
        with open(f"{tag}.toml", "w") as f:
            f.write(sphere_file(data, stages, law, effects))
        secs = run(
            [args.smectite, "simulate", "--params", f"{tag}.toml", "--threads", "1", "--out", f"ours_{tag}"],
            f"ours_{tag}.log",
            args.reuse,
        )
        print(f"{name}: smectite {secs:.0f} s", flush=True)
        ours = read_ours(f"ours_{tag}/curve.csv")
        logs = {}
        for peer in peers:
            deck = lammps_deck(data, stages, law) if peer == "lammps" else liggghts_deck(data, stages, law, effects)
            with open(f"in.{peer}_{tag}", "w") as f:
                f.write(deck)
            exe = "lmp" if peer == "lammps" else "liggghts"
            secs = run([exe, "-in", f"in.{peer}_{tag}", "-log", f"{peer}_{tag}.log", "-screen", "none"], f"{peer}_{tag}.out", args.reuse)
            print(f"{name}: {peer} {secs:.0f} s", flush=True)
            logs[peer] = read_peer_log(f"{peer}_{tag}.log", stages)
            for row in compare(ours, logs[peer], stages):
                table.append((name, f"ours / {peer}") + row)
        if len(logs) == 2:
            # The peers against each other: the scale of what agreement means.
            for row in compare(logs["liggghts"], logs["lammps"], stages):
                table.append((name, "liggghts / lammps") + row)
    print()
    print("| case | codes (a / b) | stage | steps (a / b) | max rel. diff. σ_zz | Z at end (a / b) |")
    print("|---|---|---|---|---|---|")
    for name, peer, stage, end_a, end_b, worst, z_a, z_b in table:
        if end_a is None:
            print(f"| {name} | {peer} | {stage} | did not end in both | | |")
            continue
        diff = "below the floor" if math.isnan(worst) else f"{100 * worst:.2f} %"
        print(f"| {name} | {peer} | {stage} | {end_a} / {end_b} | {diff} | {z_a:.3f} / {z_b:.3f} |")


if __name__ == "__main__":
    main()
