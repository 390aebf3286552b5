#!/usr/bin/env bash
# Diagnoses of recordings made from other specimens (other packings) than the simulated one: the
# quick.toml model with the parameter set tests/data/quick_params.toml, one concealed effect each,
# diagnosed with the defaults (with the DEM: the specimen scatter of 4 other packings, the
# calibrated parameters' prior and the full simulation after the fit), and without the specimen
# scatter (--specimens 0) for comparison. The figures are in docs/DIAGNOSE.md ("Recordings of other
# specimens"). About 5 minutes on 2 cores; pass diagnose options after the directories to diagnose
# both columns with them (e.g. --no-rerun: without the full simulations).
#   scripts/diagnose-other-specimens.sh [BUILD_DIR] [OUT_DIR] [DIAGNOSE_OPTION ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
C=${1:-$root/build}/calibrate/calibrate
D=${2:-$root/out/other-specimens}
shift $(( $# < 2 ? $# : 2 ))
mkdir -p "$D"
cd "$root"
. scripts/quick-model.sh
sim --set particles.seed=7 --out "$D/s7"
sim --set particles.seed=11 --out "$D/s11"
sim --set particles.seed=21 --out "$D/s21"
sim --set particles.seed=22 --set bonds.softening_ratio=1.0 --out "$D/s22_softening"
sim --set particles.seed=23 --set bonds.strength_weibull_modulus=3 --out "$D/s23_weibull"
rec --curve "$D/s7/curve.csv" --noise-percent 2 --hz 100 --seed 4 --out "$D/null.csv"
rec --curve "$D/s11/curve.csv" --effect machine_compliance=0.03 --noise-percent 2 --hz 100 --baseline-N 0.5 --seed 5 --out "$D/compliance.csv"
rec --curve "$D/s21/curve.csv" --effect blade_friction=0.12 --noise-percent 2 --hz 300 --seed 8 --out "$D/friction.csv"
rec --curve "$D/s21/curve.csv" --effect seating_offset=0.5,2 --noise-percent 2 --hz 200 --seed 9 --out "$D/seating.csv"
rec --curve "$D/s22_softening/curve.csv" --noise-percent 1.5 --hz 200 --baseline-N -0.4 --seed 10 --out "$D/softening.csv"
rec --curve "$D/s23_weibull/curve.csv" --noise-percent 2 --hz 150 --seed 11 --out "$D/weibull.csv"
for r in null compliance friction seating softening weibull; do
  for column in defaults specimens0; do
    extra=(); [ "$column" = specimens0 ] && extra=(--specimens 0)
    "$C" diagnose --config examples/rice_straw/quick.toml --params tests/data/quick_params.toml --recording "$D/$r.csv" \
        "${extra[@]}" "$@" --out "$D/diag_${r}_$column" | grep -E '^verdict|^  [A-Za-z_]+ = ' | sed "s|^|$r, $column: |"
  done
done
