#!/bin/bash
# Engine speed side by side with LAMMPS (`gran/hooke/history`, Debian's
# build) on the peers' dense states (bench/dem-peers/RESULTS.md): our
# `dense_bench` and LAMMPS's timed segment run alternately, in pairs that
# swap which goes first, so that a load change hits both about equally.
# Per case it prints each pair's loop times and the ratio of the loop rates
# (ours / LAMMPS's = LAMMPS loop time / ours, same steps and spheres), their
# median, min and max, σ_zz and Z of both at the last step, and the peak
# resident memory of each process (`/usr/bin/time -v`; under mpirun the
# largest rank's). The last line is `ratio_1core=<median> ratio_2core=<median>`,
# the medians over every pair of the 1-thread (1-rank) and 2-thread (2-rank) cases.
#
# usage: bench/peers.sh [--pairs K] [--cases N:T,...] [--steps N:S,...] [--work DIR] [--ours BINARY]
#   --pairs   pairs per case (default 3)
#   --cases   spheres:threads (LAMMPS: MPI ranks), default 1000:1,15000:1,1000:2,15000:2
#   --steps   steps per run by sphere count, default 1000:40000,15000:4000
#   --work    folder for logs (default runs/peers)
#   --ours    a dense_bench binary to run instead of building this checkout's
#             (e.g. a copy from an older commit, to compare builds)
# Needs ../shared/bench/dem-peers beside the repository (SHARED=... to move it).
set -euo pipefail
source "$(dirname "$0")/peers-lib.sh"

PAIRS=3
CASES="1000:1,15000:1,1000:2,15000:2"
STEPS="1000:40000,15000:4000"
WORK="$ROOT/runs/peers"
OURS=""
while [ $# -gt 0 ]; do
    case "$1" in
        --pairs) PAIRS="$2"; shift 2 ;;
        --cases) CASES="$2"; shift 2 ;;
        --steps) STEPS="$2"; shift 2 ;;
        --work) WORK="$2"; shift 2 ;;
        --ours) OURS="$2"; shift 2 ;;
        *) echo "peers.sh: unknown argument '$1' (expected --pairs, --cases, --steps, --work or --ours)" >&2; exit 2 ;;
    esac
done
[[ "$PAIRS" =~ ^[1-9][0-9]*$ ]] || { echo "peers.sh: --pairs must be a positive integer, got '$PAIRS'" >&2; exit 2; }

steps_for() {
    local entry
    for entry in ${STEPS//,/ }; do
        [ "${entry%%:*}" = "$1" ] && { echo "${entry#*:}"; return; }
    done
    echo "peers.sh: --steps names no step count for N=$1" >&2
    exit 2
}

peers_install lmp:lammps mpirun:openmpi-bin
if [ -z "$OURS" ]; then
    cargo build --release -p smectite-dem --example dense_bench --manifest-path "$ROOT/Cargo.toml"
    OURS="$ROOT/target/release/examples/dense_bench"
fi
[ -x "$OURS" ] || { echo "peers.sh: --ours must name an executable dense_bench, got '$OURS'" >&2; exit 2; }
mkdir -p "$WORK/logs"
# LAMMPS's deck reads data/dense_N*.data from its working folder.
ln -sfn "$SHARED/data" "$WORK/data"
RESULTS="$WORK/results.tsv"
: > "$RESULTS"

rss_mb() { awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$1"; }

run_ours() { # N T S TAG
    local log="$WORK/logs/$4.log"
    /usr/bin/time -v -o "$log.time" "$OURS" --state "$SHARED/dense_N$1.txt" \
        --steps "$3" --threads "$2" > "$log"
    echo "$(awk '/^loop time:/ {print $3}' "$log")" \
        "$(awk '/^final sigma_zz:/ {print $3}' "$log")" \
        "$(awk '/^final mean coordination number:/ {print $5}' "$log")" \
        "$(rss_mb "$log.time")"
}

run_lammps() { # N NP S TAG
    local log="$WORK/logs/$4.log"
    (cd "$WORK" && /usr/bin/time -v -o "$log.time" $(peers_launch "$2") lmp \
        -in "$SHARED/inputs/in.lmp_timed" -var N "$1" -var S "$3" -var TH "$3" \
        -log "$log" -screen none)
    # The thermo line of the last step: step time phi Z ke pxx pyy pzz lz.
    echo "$(awk '/^Loop time of/ {t = $4} END {print t}' "$log")" \
        "$(awk -v s="$3" '$1 == s && NF == 9 {print $8}' "$log" | tail -1)" \
        "$(awk -v s="$3" '$1 == s && NF == 9 {print $4}' "$log" | tail -1)" \
        "$(rss_mb "$log.time")"
}

for case in ${CASES//,/ }; do
    N="${case%%:*}"; T="${case#*:}"; S="$(steps_for "$N")"
    for k in $(seq 1 "$PAIRS"); do
        load="$(cut -d' ' -f1 /proc/loadavg)"
        tag="N${N}_t${T}_p${k}"
        if [ $((k % 2)) -eq 1 ]; then
            ours="$(run_ours "$N" "$T" "$S" "ours_$tag")"
            lammps="$(run_lammps "$N" "$T" "$S" "lammps_$tag")"
        else
            lammps="$(run_lammps "$N" "$T" "$S" "lammps_$tag")"
            ours="$(run_ours "$N" "$T" "$S" "ours_$tag")"
        fi
        echo "$N $T $S $k $load $ours $lammps" >> "$RESULTS"
    done
done

python3 - "$RESULTS" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
cases, by_cores = {}, {}
for n, t, s, k, load, ot, osz, oz, orss, lt, lsz, lz, lrss in rows:
    cases.setdefault((int(n), int(t), int(s)), []).append(
        (int(k), float(load), float(ot), float(osz), float(oz), float(orss),
         float(lt), float(lsz), float(lz), float(lrss)))
for (n, t, s), pairs in cases.items():
    print(f"N{n}, {t} thread(s) vs {t} rank(s), {s} steps, {len(pairs)} pairs")
    ratios = []
    for k, load, ot, osz, oz, orss, lt, lsz, lz, lrss in pairs:
        ratio = lt / ot
        ratios.append(ratio)
        by_cores.setdefault(t, []).append(ratio)
        print(f"  pair {k}: ours {ot:.3f} s, lammps {lt:.3f} s, rate ratio {ratio:.3f}, load before {load}")
    print(f"  rate ratio ours/lammps: median {statistics.median(ratios):.3f}, "
          f"min {min(ratios):.3f}, max {max(ratios):.3f}")
    _, _, _, osz, oz, orss, _, lsz, lz, lrss = pairs[-1]
    print(f"  last step: sigma_zz ours {osz:.6e} Pa, lammps {lsz:.6e} Pa "
          f"({100 * (osz - lsz) / lsz:+.3f} %); Z ours {oz:.4f}, lammps {lz:.4f} ({oz - lz:+.4f})")
    print(f"  peak RSS: ours {max(p[5] for p in pairs):.1f} MB, "
          f"lammps {max(p[9] for p in pairs):.1f} MB (largest rank)")
med = lambda t: f"{statistics.median(by_cores[t]):.3f}" if t in by_cores else "none"
print(f"ratio_1core={med(1)} ratio_2core={med(2)}")
PY
