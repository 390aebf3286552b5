#!/usr/bin/env bash
# A one-node SLURM cluster on localhost, the quick calibration on it, and the comparison with the
# local executor: summary.json must be identical apart from timings.
#   bash scripts/slurm-test.sh [BUILD_DIR] [CONFIG]      (defaults: build, examples/rice_straw/quick.toml)
# Installs slurm-wlm and munge with apt-get when missing (needs root). State, logs and the
# config live in a temporary directory; the daemons are stopped on exit. Exit status: 0 when the
# runs agree; 1 on a mismatch or a failure of a cluster that should work; 2 when SLURM cannot run
# here (no root to install or start the daemons) — with the reason, never a faked success.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BUILD=${1:-build}
CONFIG=${2:-examples/rice_straw/quick.toml}
CALIBRATE="$ROOT/$BUILD/calibrate/calibrate"
say() { echo "slurm-test: $*"; }
cannot() { say "SKIPPED, SLURM cannot run here: $*" >&2; exit 2; }
die() { say "FAILED: $*" >&2; exit 1; }

[ -x "$CALIBRATE" ] || die "no $CALIBRATE: build first (cmake --build $BUILD --target calibrate)"
[ -f "$CONFIG" ] || die "no config $CONFIG"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
  [ "$(id -u)" = 0 ] || cannot "slurm-wlm and munge are not installed and installing them needs root"
  command -v apt-get >/dev/null || cannot "slurm-wlm and munge are not installed and there is no apt-get"
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null 2>&1 ||
    { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null; } ||
    cannot "apt-get install slurm-wlm munge failed (no network or no package archive?)"
fi
# python3 compares the two summaries below (scripts/setup.sh installs it; a bare machine may lack it)
if ! command -v python3 >/dev/null; then
  [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null || cannot "python3 is not installed (bash scripts/setup.sh installs it)"
  say "installing python3"
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3 >/dev/null 2>&1 ||
    { apt-get update >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3 >/dev/null; } ||
    cannot "apt-get install python3 failed (no network or no package archive?)"
fi
[ "$(id -u)" = 0 ] || cannot "slurmd must run as root to start jobs as their user; run this script as root"

WORK=$(mktemp -d /tmp/demcal-slurm-XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  if [ "${KEEP:-0}" = 1 ] || [ "${FAILED:-0}" = 1 ]; then say "logs kept in $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
FAILED=1
mkdir -p "$WORK"/{munge,spool/ctld,spool/d,log,run}

# munge: a key of our own and a socket in the temporary directory.
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$WORK/munge"; chmod 400 "$WORK/munge/munge.key"
SOCK="$WORK/munge/munge.socket"
munged --force --key-file="$WORK/munge/munge.key" --socket="$SOCK" --pid-file="$WORK/munge/munged.pid" \
       --log-file="$WORK/log/munged.log" --seed-file="$WORK/munge/munged.seed" ||
  die "munged did not start: $(tail -n 3 "$WORK/log/munged.log" 2>/dev/null)"
sleep 0.5
PIDS+=("$(cat "$WORK/munge/munged.pid")")

CPUS=$(nproc)
MEM=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
HOST=localhost
cat > "$WORK/slurm.conf" <<CONF
ClusterName=demcal-test
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$WORK/spool/ctld
SlurmdSpoolDir=$WORK/spool/d
SlurmctldPidFile=$WORK/run/slurmctld.pid
SlurmdPidFile=$WORK/run/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
SwitchType=switch/none
LaunchParameters=enable_nss_slurm
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=600
KillWait=5
NodeName=$HOST NodeHostname=$(hostname) NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$WORK/slurm.conf"

slurmctld -f "$SLURM_CONF" -i >"$WORK/log/slurmctld.out" 2>&1 ||
  die "slurmctld did not start: $(tail -n 3 "$WORK/log/slurmctld.out" "$WORK/log/slurmctld.log" 2>/dev/null)"
sleep 1
[ -f "$WORK/run/slurmctld.pid" ] && PIDS+=("$(cat "$WORK/run/slurmctld.pid")")
slurmd -f "$SLURM_CONF" -N "$HOST" >"$WORK/log/slurmd.out" 2>&1 ||
  die "slurmd did not start: $(tail -n 3 "$WORK/log/slurmd.out" "$WORK/log/slurmd.log" 2>/dev/null)"
sleep 1
[ -f "$WORK/run/slurmd.pid" ] && PIDS+=("$(cat "$WORK/run/slurmd.pid")")

say "waiting for node $HOST to be idle"
state=""
for _ in $(seq 1 60); do
  state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  case "$state" in idle*) break ;; esac
  sleep 1
done
case "$state" in idle*) ;; *)
  die "node $HOST is '${state:-not reported}' after 60 s; slurmd log: $(tail -n 5 "$WORK/log/slurmd.log" 2>/dev/null | tr '\n' ' ')" ;;
esac
say "cluster up: $CPUS CPUs on $HOST"

# A trivial job first: if this fails the cluster is broken, not the calibration.
echo '#!/bin/sh
echo hello from $SLURM_JOB_ID' > "$WORK/hello.sh"
jid=$(sbatch --parsable --output="$WORK/hello.out" "$WORK/hello.sh") || die "sbatch of a trivial job failed"
for _ in $(seq 1 60); do [ -s "$WORK/hello.out" ] && ! squeue -h -j "$jid" 2>/dev/null | grep -q . && break; sleep 1; done
grep -q hello "$WORK/hello.out" 2>/dev/null || die "a trivial job did not run: $(tail -n 5 "$WORK/log/slurmd.log" | tr '\n' ' ')"

JOBS=$(( CPUS > 1 ? CPUS : 1 ))
say "local run of $CONFIG"
"$CALIBRATE" run "$CONFIG" --out "$WORK/local" --jobs "$JOBS" --quiet --no-report >"$WORK/local.out" 2>&1 ||
  die "the local run failed: $(tail -n 3 "$WORK/local.out")"
say "SLURM run of $CONFIG"
"$CALIBRATE" run "$CONFIG" --out "$WORK/slurm" --executor slurm --poll 1 --grace 5 --time 00:30:00 --quiet --no-report \
  >"$WORK/slurm.out" 2>&1 || die "the SLURM run failed: $(tail -n 3 "$WORK/slurm.out")"
arrays=$(ls "$WORK/slurm/slurm/"*.jobs 2>/dev/null | wc -l)
[ "$arrays" -ge 3 ] || die "expected a job array per stage in $WORK/slurm/slurm, found $arrays"

python3 - "$WORK/local/summary.json" "$WORK/slurm/summary.json" <<'PY' || die "summary.json differs between the local and the SLURM run"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for s in (a, b):
    s.pop("timings_s", None)
if a != b:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            print(f"slurm-test: differs: {k}", file=sys.stderr)
    sys.exit(1)
print(f"slurm-test: summary.json identical apart from timings (status {a.get('status')}, "
      f"{a['evaluations']['total']} evaluations)")
PY
FAILED=0
say "PASSED: $arrays job arrays, results identical to the local executor"
