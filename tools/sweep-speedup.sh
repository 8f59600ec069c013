#!/usr/bin/env bash
# Issue 16 acceptance measurement: the squeeze grid (data/sweeps/squeeze_grid.json, 20 runs) with
# `femplan sweep --jobs 1` and with `--jobs 2`, each into a fresh temporary folder; prints both
# wall times, the speed-up, each run's CPU time (user + sys of femplan and its children) and the
# load average before and after, since other work on the machine distorts a wall-time ratio.
# Usage: tools/sweep-speedup.sh [FEMPLAN] [SWEEP.json]   (defaults: build/demos/femplan, the squeeze grid)
set -euo pipefail
cd "$(dirname "$0")/.."
FEMPLAN="${1:-build/demos/femplan}"
SWEEP="${2:-data/sweeps/squeeze_grid.json}"
TMP="$(mktemp -d /tmp/sweep-speedup-XXXXXX)"
trap 'rm -rf "$TMP"' EXIT

measure() { # jobs -> "wall cpu" in seconds
  local jobs=$1 start end
  start=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$TMP/time.$jobs" "$FEMPLAN" sweep "$SWEEP" --out "$TMP/jobs$jobs" --jobs "$jobs" --quiet
  end=$(date +%s.%N)
  awk -v s="$start" -v e="$end" '{printf "%.2f %.2f\n", e - s, $1 + $2}' "$TMP/time.$jobs"
}

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
read -r wall1 cpu1 < <(measure 1)
echo "--jobs 1: wall ${wall1} s, cpu ${cpu1} s   (load $(cut -d' ' -f1-3 /proc/loadavg))"
read -r wall2 cpu2 < <(measure 2)
echo "--jobs 2: wall ${wall2} s, cpu ${cpu2} s   (load $(cut -d' ' -f1-3 /proc/loadavg))"
awk -v a="$wall1" -v b="$wall2" 'BEGIN {printf "speed-up (wall, jobs 1 / jobs 2): %.2fx (target >= 1.7x)\n", a / b}'
# Cores the sweep actually got (CPU / wall): 2 jobs can only beat 1 by as many cores as the
# machine's other work leaves them; near 1.0 for --jobs 2 means the second core was busy elsewhere.
awk -v w1="$wall1" -v c1="$cpu1" -v w2="$wall2" -v c2="$cpu2" 'BEGIN {printf "cores used (cpu / wall): jobs 1 %.2f, jobs 2 %.2f\n", c1 / w1, c2 / w2}'
for j in 1 2; do echo "jobs $j: $(grep -o '"successes": [0-9]*' "$TMP/jobs$j/summary.json" | head -1) of $(grep -o '"variants": [0-9]*' "$TMP/jobs$j/summary.json")"; done
