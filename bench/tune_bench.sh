#!/usr/bin/env bash
# Tuner throughput (issue 13, "Performance"): evaluations per second of `auvtune tune` on the
# paper scenario against runs per second of `auvtune sweep run` on the same scenario, the same
# machine, one after the other. An evaluation here is one run (one scenario, no draws), so the
# difference is the tuner's own overhead per evaluation: NLopt, the candidate's config, scoring,
# the evaluation's line. The claim: under 10 %.
#
# usage: bench/tune_bench.sh [path/to/auvtune] [evaluations]    (prints a markdown table)
#
# Two pairs: one thread each (the overhead per evaluation), and both cores (the sweep's pool
# against two tune starts side by side). Compare ratios within one invocation: the machine is
# shared.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=$(readlink -f "${1:-$here/../build/auvtune}")
n=${2:-300}
cores=$(nproc)
work=$(mktemp -d /tmp/auvtune-tune-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

cat >"$work/sweep.json" <<SPEC
{"name": "bench", "scenario": "paper-table4", "controller": "pid",
 "parameters": [{"path": "controllers.pid.kp", "range": {"from": 50, "to": 1500, "count": $n, "scale": "log"}}]}
SPEC
tune_spec() {
  cat <<SPEC
{"name": "bench", "controller": "pid",
 "parameters": [{"path": "controllers.pid.kp", "min": 1, "max": 2000, "log": true, "per_axis": true},
                {"path": "controllers.pid.kd", "min": 1, "max": 400, "log": true, "per_axis": true},
                {"path": "controllers.pid.ki", "min": 0.1, "max": 100, "log": true, "per_axis": true}],
 "scenarios": ["paper-table4"],
 "objective": [{"metric": "steps.settling_2pct_s", "reduce": "mean", "penalty": 5}],
 "optimizer": {"budget": $n, "starts": $1, "seed": 1}}
SPEC
}
tune_spec 1 >"$work/tune1.json"
tune_spec "$cores" >"$work/tuneN.json"

wall() {
  local TIMEFORMAT='%R'
  { time "$@" >/dev/null; } 2>&1
}
s1=$(wall "$bin" sweep run "$work/sweep.json" --out "$work/s1" --jobs 1)
t1=$(wall "$bin" tune "$work/tune1.json" --out "$work/t1" --jobs 1)
sN=$(wall "$bin" sweep run "$work/sweep.json" --out "$work/sN" --jobs "$cores")
tN=$(wall "$bin" tune "$work/tuneN.json" --out "$work/tN" --jobs "$cores")

awk -v n="$n" -v c="$cores" -v s1="$s1" -v t1="$t1" -v sN="$sN" -v tN="$tN" 'BEGIN {
  printf "| figure (%d runs or evaluations of paper-table4, whole commands) | value |\n|---|---|\n", n
  printf "| sweep run, 1 thread | %.2f s, %.1f runs/s |\n", s1, n / s1
  printf "| tune, 1 thread, 1 start | %.2f s, %.1f evaluations/s |\n", t1, n / t1
  printf "| tuner overhead per evaluation, 1 thread (target < 10 %%) | %+.1f %% |\n", 100 * (t1 - s1) / s1
  printf "| sweep run, %d threads | %.2f s, %.1f runs/s |\n", c, sN, n / sN
  printf "| tune, %d threads, %d starts side by side | %.2f s, %.1f evaluations/s |\n", c, c, tN, n / tN
  printf "| tuner overhead per evaluation, %d threads | %+.1f %% |\n", c, 100 * (tN - sN) / sN
}'
