#!/usr/bin/env bash
# Sweep throughput (issue 6, "Performance"): a 1,000-run sweep of the paper scenario without time
# series against 1,000 x one run's time / cores. The claim: at most 1.1 x that, i.e. the workers
# scale to the cores and the overhead per run (config, metrics, result line) stays under 10 %.
#
# usage: bench/sweep_bench.sh [path/to/auvtune] [runs]     (prints a markdown table)
#
# One run's time is the median over 7 `auvtune run --json` of engine.wall_s (the simulation loop
# alone) at the middle of the swept range; the per-run overhead is measured by the same sweep on
# one thread. Compare ratios within one invocation: the machine is shared.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=$(readlink -f "${1:-$here/../build/auvtune}")
runs=${2:-1000}
cores=$(nproc)
work=$(mktemp -d /tmp/auvtune-sweep-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

cat >"$work/spec.json" <<SPEC
{"name": "bench", "scenario": "paper-table4", "controller": "pid",
 "parameters": [{"path": "controllers.pid.kp", "range": {"from": 50, "to": 150, "count": $runs}}]}
SPEC

one=()
for i in $(seq 7); do
  "$bin" run --scenario paper-table4 --controller pid --set controllers.pid.kp=[100,100,100] --json "$work/one.json" >/dev/null
  one+=("$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["engine"]["wall_s"])' "$work/one.json")")
done
t_one=$(printf '%s\n' "${one[@]}" | sort -g | sed -n 4p)

# "wall user sys" seconds of a command.
timed() {
  local TIMEFORMAT='%R %U %S'
  { time "$@" >/dev/null; } 2>&1
}
read -r all_wall all_user all_sys < <(timed "$bin" sweep run "$work/spec.json" --out "$work/all")
read -r ser_wall ser_user ser_sys < <(timed "$bin" sweep run "$work/spec.json" --out "$work/serial" --jobs 1)

awk -v n="$runs" -v c="$cores" -v one="$t_one" -v all="$all_wall" -v allcpu="$(awk -v u="$all_user" -v s="$all_sys" 'BEGIN { print u + s }')" \
    -v ser="$ser_wall" -v sercpu="$(awk -v u="$ser_user" -v s="$ser_sys" 'BEGIN { print u + s }')" 'BEGIN {
  ideal = n * one / c
  printf "| figure | value |\n|---|---|\n"
  printf "| one paper run (median engine.wall_s of 7) | %.1f ms |\n", 1e3 * one
  printf "| %d runs x one run / %d cores | %.2f s |\n", n, c, ideal
  printf "| sweep of %d runs, %d threads: wall (CPU) | %.2f s (%.2f s), %.1f runs/s |\n", n, c, all, allcpu, n / all
  printf "| ratio to %d x one run / %d (target <= 1.1) | %.2f |\n", n, c, all / ideal
  printf "| sweep of %d runs, 1 thread: wall (CPU) | %.2f s (%.2f s) |\n", n, ser, sercpu
  printf "| per run on 1 thread vs one run: wall, CPU (overhead, target < 10 %%) | %.1f ms (%+.1f %%), %.1f ms (%+.1f %%) |\n", 1e3 * ser / n, 100 * (ser / n - one) / one, 1e3 * sercpu / n, 100 * (sercpu / n - one) / one
  printf "| speed-up %d threads vs 1 (wall) | %.2f |\n", c, ser / all
}'
cat /proc/loadavg | awk '{ print "\nload average at the end: " $1 ", " $2 ", " $3 " (the machine is shared)" }'
