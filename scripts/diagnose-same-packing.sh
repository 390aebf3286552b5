#!/usr/bin/env bash
# Diagnoses of recordings made from the simulated specimen itself (the quick.toml model with the
# parameter set tests/data/quick_params.toml, its own packing) with a concealed effect at magnitudes
# that are not values of a bond-law candidate's grid (softening w = 0.6 and 1.4, Weibull m = 3 and 5)
# and a seating. The figures are in docs/DIAGNOSE.md ("With the DEM"). About 4 minutes on 2 cores.
#   scripts/diagnose-same-packing.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
C=${1:-$root/build}/calibrate/calibrate
D=${2:-$root/out/same-packing}
mkdir -p "$D"
cd "$root"
. scripts/quick-model.sh
sim --out "$D/base"
sim --set bonds.softening_ratio=0.6 --out "$D/w0.6"
sim --set bonds.softening_ratio=1.4 --out "$D/w1.4"
sim --set bonds.strength_weibull_modulus=3 --out "$D/m3"
sim --set bonds.strength_weibull_modulus=5 --out "$D/m5"
rec --curve "$D/w0.6/curve.csv" --noise-percent 2 --hz 120 --baseline-N 0.2 --seed 31 --out "$D/softening_0.6.csv"
rec --curve "$D/w1.4/curve.csv" --noise-percent 1.5 --hz 250 --baseline-N -0.3 --seed 32 --out "$D/softening_1.4.csv"
rec --curve "$D/m3/curve.csv" --noise-percent 2 --hz 150 --seed 11 --out "$D/weibull_3.csv"
rec --curve "$D/m5/curve.csv" --noise-percent 1.5 --hz 100 --baseline-N 0.3 --seed 12 --out "$D/weibull_5.csv"
rec --curve "$D/base/curve.csv" --effect seating_offset=0.3,1.5 --noise-percent 2.5 --hz 80 --baseline-N 0.4 --seed 41 --out "$D/seating.csv"
for r in softening_0.6 softening_1.4 weibull_3 weibull_5 seating; do
  "$C" diagnose --config examples/rice_straw/quick.toml --params tests/data/quick_params.toml --recording "$D/$r.csv" \
      --out "$D/diag_$r" | grep -E '^verdict|^  [A-Za-z_]+ = ' | sed "s|^|$r: |"
done
