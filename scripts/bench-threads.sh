#!/usr/bin/env bash
# The 1 -> 2 thread speed-up of `calibrate bench dem`, measured so that a noisy or uneven host does
# not decide it. Usage: scripts/bench-threads.sh [ROUNDS=7] [STEPS=4000] [CALIBRATE ...]
#
# Each round runs, back to back: one thread pinned to each CPU of the first two this process may use,
# then two threads (the engine pins one to each). Medians over the rounds are printed per binary,
# with the speed-up against each CPU and against their mean rate (the harmonic mean of the two
# single-thread times: what `--threads 1` costs on average when the scheduler picks the CPU). On a
# VM whose two CPUs differ in speed (seen here: by 20-30 %, either one the slower, changing within
# hours), the speed-up against one CPU alone says more about that CPU than about the engine.
# Several binaries are interleaved round by round, so that they are compared under the same load.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-7}
steps=${2:-4000}
shift $(($# < 2 ? $# : 2))
bins=("$@")
[ ${#bins[@]} -gt 0 ] || bins=(build/calibrate/calibrate)
mapfile -t cpus < <(taskset -pc $$ | sed 's/.*: //' | tr ',' '\n' | while IFS=- read -r a b; do seq "$a" "${b:-$a}"; done)
[ ${#cpus[@]} -ge 2 ] || { echo "bench-threads.sh: needs two CPUs, this process may use ${#cpus[@]}" >&2; exit 1; }
us_per_step() {  # BIN THREADS [taskset CPU]
  local cmd=("$1" bench dem --threads "$2" --steps "$steps")
  [ $# -gt 2 ] && cmd=(taskset -c "$3" "${cmd[@]}")
  "${cmd[@]}" 2>&1 | grep -oE '[0-9.]+ us/step' | cut -d' ' -f1
}
declare -A t
for _ in $(seq "$rounds"); do
  for b in "${bins[@]}"; do
    t[$b,a]+=" $(us_per_step "$b" 1 "${cpus[0]}")"
    t[$b,b]+=" $(us_per_step "$b" 1 "${cpus[1]}")"
    t[$b,2]+=" $(us_per_step "$b" 2)"
  done
done
median() { tr ' ' '\n' <<<"$1" | sed '/^$/d' | sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
for b in "${bins[@]}"; do
  a=$(median "${t[$b,a]}"); c=$(median "${t[$b,b]}"); two=$(median "${t[$b,2]}")
  awk -v bin="$b" -v a="$a" -v c="$c" -v two="$two" -v ca="${cpus[0]}" -v cb="${cpus[1]}" -v r="$rounds" -v s="$steps" 'BEGIN {
    hm = 2 / (1 / a + 1 / c)
    printf "%s (%d rounds of %d steps, median us/step)\n", bin, r, s
    printf "  1 thread on CPU %s: %.1f   on CPU %s: %.1f   mean rate: %.1f\n", ca, a, cb, c, hm
    printf "  2 threads: %.1f\n", two
    printf "  speed-up 1 -> 2 threads: %.2fx against CPU %s, %.2fx against CPU %s, %.2fx against the mean rate\n", a / two, ca, c / two, cb, hm / two
  }'
done
