#!/usr/bin/env bash
# Issue 16 acceptance: the sweep.sbatch that `femplan sweep --emit slurm` writes runs for real.
# Starts a one-node Slurm on this machine (munged, slurmctld, slurmd; generated munge key and
# slurm.conf, every file in a temporary folder, all stopped at the end), submits the emitted job
# array for a small sweep unmodified, waits for it, runs `femplan sweep-collect`, and checks that
# the summary equals that of the same sweep run by GNU parallel (frames_per_s, a timing, left out).
# Exit 0: equal; 1: a difference or an error; 77 (CTest SKIP_RETURN_CODE): the Slurm daemons
# could not start here, with the reason printed (never a silent pass).
# Usage: run_slurm_sweep_test.sh FEMPLAN SOURCE_DIR
set -uo pipefail
FEMPLAN="$1"
SOURCE_DIR="$2"
SKIP=77

skip() { echo "SKIPPED: $*"; exit $SKIP; }
fail() { echo "FAILED: $*"; exit 1; }

for tool in munged slurmctld slurmd sbatch sinfo scontrol parallel; do
  command -v "$tool" > /dev/null 2>&1 || skip "$tool is not installed (tools/install-deps.sh --tests installs slurm-wlm, munge and parallel)"
done
[ "$(id -u)" -eq 0 ] || skip "needs root: slurmd must start jobs as their user, and this test runs SlurmUser=root (run tools/run-tests.sh as root)"

TMP="$(mktemp -d /tmp/femplan-slurm-XXXXXX)"
chmod 0755 "$TMP"
PIDS=()
cleanup() {
  # Only the daemons this script started, by their pids.
  for pid in "${PIDS[@]}"; do kill "$pid" 2> /dev/null; done
  sleep 1
  for pid in "${PIDS[@]}"; do kill -9 "$pid" 2> /dev/null; done
  if [ "${KEEP_SLURM_TMP:-0}" != "1" ]; then rm -rf "$TMP"; else echo "kept $TMP"; fi
}
trap cleanup EXIT

show_logs() { for f in "$TMP"/*.log; do echo "--- $f"; tail -n 15 "$f"; done; }

# munge: a fresh key, its own socket.
dd if=/dev/urandom of="$TMP/munge.key" bs=1 count=1024 status=none
chmod 0400 "$TMP/munge.key"
munged --key-file="$TMP/munge.key" --socket="$TMP/munge.socket" --pid-file="$TMP/munged.pid" --log-file="$TMP/munged.log" \
  --seed-file="$TMP/munged.seed" --foreground --force > "$TMP/munged.out.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$TMP/munge.socket" ] && break; sleep 0.1; done
[ -S "$TMP/munge.socket" ] || { show_logs; skip "munged did not start (log above)"; }

# Ports away from the defaults (6817/6818), so that a real Slurm on the machine is not disturbed.
BASE=$((20000 + ($$ % 20000)))
HOST="$(hostname -s)"
cat > "$TMP/slurm.conf" << CONF
ClusterName=femplantest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$BASE
SlurmdPort=$((BASE + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$TMP/munge.socket
CredType=cred/munge
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MaxArraySize=10000
NodeName=localhost NodeAddr=127.0.0.1 NodeHostname=$HOST CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$TMP/state" "$TMP/spool"
export SLURM_CONF="$TMP/slurm.conf"
slurmctld -D -c > "$TMP/slurmctld.out.log" 2>&1 &
PIDS+=($!)
slurmd -D -N localhost > "$TMP/slurmd.out.log" 2>&1 &
PIDS+=($!)
up=0
for _ in $(seq 60); do
  if sinfo -h -N -o '%T' 2> /dev/null | grep -qE '^(idle|mixed|allocated)'; then up=1; break; fi
  for pid in "${PIDS[@]}"; do kill -0 "$pid" 2> /dev/null || break 2; done
  sleep 0.5
done
if [ $up -ne 1 ]; then
  show_logs
  skip "the one-node Slurm did not come up in 30 s (sinfo: $(sinfo -h -N -o '%N %T %E' 2>&1 | head -1)); logs above"
fi
echo "slurm up: $(sinfo -h -N -o '%N %T %c CPUs')"

# The small sweep: the squeeze grid's corners (gap 0.18 / 0.10 m x push 3 / 10 m/s^2), 3 s at most
# each: the narrow gap with the weak push does not get through, the others do.
SWEEP="$TMP/small_sweep.json"
cat > "$SWEEP" << JSON
{"scene": "$SOURCE_DIR/data/scenes/parallel_plates_soft_robot.json",
 "vary": {"gap": {"values": [0.18, 0.10], "sets": {
            "bodies[left_plate].position[0]": {"scale": -0.5, "offset": -0.27},
            "bodies[left_plate].fixed[0].min[0]": {"scale": -0.5, "offset": -0.55},
            "bodies[left_plate].fixed[0].max[0]": {"scale": -0.5, "offset": -0.53},
            "bodies[right_plate].position[0]": {"scale": 0.5, "offset": 0.27},
            "bodies[right_plate].fixed[0].min[0]": {"scale": 0.5, "offset": 0.53},
            "bodies[right_plate].fixed[0].max[0]": {"scale": 0.5, "offset": 0.55}}},
          "follower.acceleration": [3, 10]},
 "run_args": ["--no-render", "--quiet", "--duration", "3"], "timeout_s": 120}
JSON

"$FEMPLAN" sweep "$SWEEP" --out "$TMP/parallel" --jobs 2 || fail "femplan sweep --jobs 2 failed"
"$FEMPLAN" sweep "$SWEEP" --out "$TMP/slurm" --emit slurm || fail "femplan sweep --emit slurm failed"
grep -q '^#SBATCH --array=1-4$' "$TMP/slurm/sweep.sbatch" || fail "sweep.sbatch is not an array 1-4: $(cat "$TMP/slurm/sweep.sbatch")"
echo "submitting $TMP/slurm/sweep.sbatch"
# --wait: returns when every array task has ended (its status: the worst task's; a variant that
# fails its checks is a result, so the status is reported, not required to be 0).
timeout 300 sbatch --wait "$TMP/slurm/sweep.sbatch"
echo "sbatch --wait exit status $?"
n_out=$(ls "$TMP/slurm/slurm/"*.out 2> /dev/null | wc -l)
[ "$n_out" -eq 4 ] || { show_logs; fail "expected 4 Slurm task outputs in $TMP/slurm/slurm, found $n_out"; }
"$FEMPLAN" sweep-collect "$TMP/slurm" || fail "femplan sweep-collect failed"

# Same summary: summary.json entirely, summary.csv without its frames_per_s column.
col=$(head -1 "$TMP/parallel/summary.csv" | tr ',' '\n' | grep -n '^frames_per_s$' | cut -d: -f1)
for d in parallel slurm; do cut -d, -f"$col" --complement "$TMP/$d/summary.csv" > "$TMP/$d.csv"; done
diff "$TMP/parallel.csv" "$TMP/slurm.csv" || fail "summary.csv differs between parallel and Slurm"
diff "$TMP/parallel/summary.json" "$TMP/slurm/summary.json" || fail "summary.json differs between parallel and Slurm"
echo "summary.csv (parallel = Slurm, frames_per_s left out):"
cat "$TMP/slurm.csv"
echo "PASSED: the emitted Slurm array gives the same summary as GNU parallel"
