#!/usr/bin/env bash
# Diagnoses of recordings made outside demcal's code (scripts/independent_recording.py: its own
# compliance, two other seating laws, friction on the running maximum, a load-cell drift, coloured
# noise, a load resolution, Instron CSV and Zwick TSV in kN) from quick.toml curves, as given or
# with the bond parameters 2-6 % off. The figures are in docs/DIAGNOSE.md ("Independent
# recordings"). About 11 minutes on 2 cores; pass diagnose options after the directories to
# diagnose with them (e.g. --specimens 0 --calibrated-sd 0: without the specimen scatter and the
# prior, both on by default with the DEM). Needs python3 (standard library only; scripts/setup.sh
# installs it), which the test suite does not.
#   scripts/diagnose-independent.sh [BUILD_DIR] [OUT_DIR] [DIAGNOSE_OPTION ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
C=${1:-$root/build}/calibrate/calibrate
D=${2:-$root/out/independent}
shift $(( $# < 2 ? $# : 2 ))
mkdir -p "$D"
cd "$root"
. scripts/quick-model.sh
G="python3 scripts/independent_recording.py"
# the bond parameters as given, and three perturbed bases (each override follows quick-model.sh's)
sim --out "$D/base"
sim --set bonds.normal_stiffness_N_m3=3.28e10 --set bonds.critical_normal_stress_Pa=1.92e6 \
    --set bonds.critical_tangential_stress_Pa=2.05e6 --out "$D/base2"
sim --set bonds.normal_stiffness_N_m3=3.0e10 --set bonds.critical_normal_stress_Pa=2.06e6 \
    --set bonds.critical_tangential_stress_Pa=1.97e6 --set bonds.softening_ratio=1.5 --out "$D/soft"
sim --set bonds.normal_stiffness_N_m3=3.15e10 --set bonds.strength_weibull_modulus=4 --out "$D/weib"
$G curve="$D/base/curve.csv" effect=compliance:0.02 noise=2 rho=0.5 hz=60 base=0.4 pre=0.5 fmt=zwick seed=1 quant=0.01 out="$D/c1.tsv"
$G curve="$D/base2/curve.csv" effect=compliance:0.045 noise=1 rho=0.3 hz=250 base=-0.7 pre=0.3 seed=2 out="$D/c2.csv"
$G curve="$D/base/curve.csv" effect=seating_hyp:0.5,2 noise=2.5 rho=0.2 hz=120 base=0.2 pre=0.6 seed=3 out="$D/c3.csv"
$G curve="$D/base2/curve.csv" effect=seating_lin:0.8,4 noise=1.5 hz=30 base=0.9 pre=0.8 fmt=zwick seed=4 out="$D/c4.tsv"
$G curve="$D/base2/curve.csv" effect=friction_max:0.15 noise=2 rho=0.4 hz=200 base=0 pre=0.4 seed=5 out="$D/c5.csv"
$G curve="$D/base/curve.csv" effect=friction_max:0.07 noise=3 hz=400 base=-0.3 pre=0.5 seed=6 quant=0.05 out="$D/c6.csv"
$G curve="$D/base2/curve.csv" noise=2 rho=0.3 hz=80 base=0.5 pre=0.4 seed=7 out="$D/n1.csv"
$G curve="$D/base/curve.csv" noise=1 hz=25 base=-0.2 pre=0.7 fmt=zwick seed=8 out="$D/n2.tsv"
$G curve="$D/soft/curve.csv" noise=2 rho=0.2 hz=100 base=0.3 pre=0.4 seed=9 out="$D/s1.csv"
$G curve="$D/weib/curve.csv" noise=1.5 hz=150 base=0.1 pre=0.5 seed=10 out="$D/w1.csv"
$G curve="$D/base/curve.csv" effect=drift:1.5 noise=2 hz=100 base=0 pre=0.4 seed=11 out="$D/o1.csv"
for r in c1.tsv c2.csv c3.csv c4.tsv c5.csv c6.csv n1.csv n2.tsv s1.csv w1.csv o1.csv; do
  # the Zwick exports carry no speed: it is declared here, for all alike
  "$C" diagnose --config examples/rice_straw/quick.toml --params tests/data/quick_params.toml --recording "$D/$r" \
      --speed 240 "$@" --out "$D/diag_${r%.*}" | grep -E '^verdict|^  [A-Za-z_]+ = ' | sed "s|^|${r%.*}: |"
done
