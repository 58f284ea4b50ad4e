#!/bin/bash
# Plain-sphere tests in LAMMPS, LIGGGHTS and smectite, on 1000 spheres from
# the shared start states: the base law (load–unload–reload from the dense
# packing, and iso-then-oedometric from a gas), rolling_friction cdt and
# cohesion sjkr (LIGGGHTS), gran/hertz/history (LAMMPS). Prints per case and
# stage the max relative difference in σ_zz along the curve and Z at the
# stage ends (bench/peers_effects.py says how they are measured).
#
# usage: bench/peers-effects.sh [WORKDIR]   (default runs/peers-effects)
# Needs ../shared/bench/dem-peers beside the repository (SHARED=... to move it).
set -euo pipefail
source "$(dirname "$0")/peers-lib.sh"
WORK="${1:-$ROOT/runs/peers-effects}"
mkdir -p "$WORK"

peers_install lmp:lammps liggghts:liggghts

cargo build --release -p smectite --manifest-path "$ROOT/Cargo.toml"
python3 "$SHARED/gen_gas.py" 1000 12345 "$WORK/gas_N1000.data" 0.3 >/dev/null
cp "$SHARED/data/dense_N1000.data" "$WORK/dense_N1000.data"

python3 "$ROOT/bench/peers_effects.py" \
    --work "$WORK" --smectite "$ROOT/target/release/smectite" --config "$ROOT/config"
