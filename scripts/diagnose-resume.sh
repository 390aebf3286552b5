#!/usr/bin/env bash
# A diagnosis cut off and resumed (docs/DIAGNOSE.md, "Resuming"): one DEM diagnosis with the
# defaults run fresh; the same one killed after KILL_S seconds and run again into the same
# directory; then once more. Prints the times, the runs read back and simulated, and whether the
# resumed diagnosis.json equals the fresh one (less the runs' times). About 2 minutes on 2 cores.
#   scripts/diagnose-resume.sh [BUILD_DIR] [OUT_DIR] [RECORDING] [KILL_S]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
C=${1:-$root/build}/calibrate/calibrate
D=${2:-$root/out/resume}
R=${3:-$root/examples/rice_straw/recordings/compliance_240.csv}
K=${4:-12}
cd "$root"
args=(diagnose --config examples/rice_straw/quick.toml --params tests/data/quick_params.toml --recording "$R")
rm -rf "$D/fresh" "$D/cut"
mkdir -p "$D"
timed() {  # LABEL OUT_DIR: one diagnosis, its wall time and the printout's last line
  local s e
  s=$(date +%s.%N)
  "$C" "${args[@]}" --out "$2" >"$2.out" 2>&1
  e=$(date +%s.%N)
  echo "$1: $(awk -v s="$s" -v e="$e" 'BEGIN { printf "%.1f", e - s }') s; $(tail -1 "$2.out")"
}
timed fresh "$D/fresh"
set +e
timeout "$K" "$C" "${args[@]}" --out "$D/cut" >"$D/cut.killed.out" 2>&1
rc=$?
set -e
echo "cut off after $K s (exit $rc): $(find "$D/cut/simulations" -name '*.csv' 2>/dev/null | wc -l) runs kept"
timed resumed "$D/cut"
timed again "$D/cut"
python3 - "$D/fresh/diagnosis.json" "$D/cut/diagnosis.json" <<'P'
import json, sys
def load(p):
    j = json.load(open(p))
    j.pop("wall_s", None); j.pop("simulations", None)  # the runs' times
    return j
a, b = (load(p) for p in sys.argv[1:3])
print("verdict", a["verdict"]["missing_physics"], "| resumed diagnosis.json equals the fresh one:", json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True))
P
