#!/usr/bin/env bash
# The sweep on a real Slurm (issue 6): brings up a single-node cluster on this machine by hand
# (Debian's slurmctld, slurmd, slurm-client and munge; there is no systemd), writes a sweep's
# sbatch script with `auvtune sweep slurm`, submits it as an 8-task array, waits, merges, and
# checks that the merge equals a local `auvtune sweep run` of the same spec (byte for byte apart
# from timings). The daemons are stopped by their pids; nothing outside a temporary folder is
# touched apart from the packages, /run/munge and the munge key that the munge package made.
#
# usage: tests/studies/slurm/test_slurm.sh [path/to/auvtune]      (as root: it installs packages)
#
# Pitfalls met on this machine (gVisor, no systemd), each handled below:
# - the cgroup plugins fail: ProctrackType=proctrack/linuxproc, TaskPlugin=task/none;
# - sbatch --wait returns 0 even when every task failed: the outputs are checked instead;
# - munged wants /run/munge to exist, owned by munge, before it starts;
# - the default scheduler settings made an 8-task array take 43 s instead of 6:
#   SchedulerParameters=batch_sched_delay=0,sched_min_interval=0 and MinJobAge=4.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=$(readlink -f "${1:-$here/../../../build/auvtune}")
[[ -x $bin ]] || { echo "test_slurm: no auvtune binary at $bin" >&2; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
t_all=$(now)

# --- 1. Packages -----------------------------------------------------------------------------
t=$(now)
missing=()
for p in slurmctld slurmd slurm-client munge; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "test_slurm: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null ||
    { apt-get update -q >/dev/null && apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null; }
fi
t_install=$(elapsed "$t")

# --- 2. A single-node cluster in a temporary folder ------------------------------------------
work=$(mktemp -d /tmp/auvtune-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  local rc=$?
  # Stopped by the pids we started them with, newest first, then waited for.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  if ((rc != 0)); then
    echo "test_slurm: FAILED; logs:" >&2
    tail -n 20 "$work"/log/*.log "$work"/sweep/logs/* 2>/dev/null >&2 || true
  fi
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

t=$(now)
mkdir -p "$work"/{etc,log,run,spool/ctld,spool/d,munge}
# munged: its own socket, pid file, log and seed in the folder; it runs as munge and checks that
# its directories are owned by munge, not writable by others, and (the socket's) searchable by all.
install -d -o munge -g munge -m 0755 /run/munge
chown munge:munge "$work/munge"
chmod 0755 "$work/munge"  # munged: clients need to reach its socket
[[ -s /etc/munge/munge.key ]] || { mungekey --create --keyfile=/etc/munge/munge.key && chown munge:munge /etc/munge/munge.key; }
socket="$work/munge/munge.socket"
setpriv --reuid=munge --regid=munge --clear-groups \
  /usr/sbin/munged --foreground --socket="$socket" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" 2>"$work/log/munged.log" &
pids+=($!)
for _ in $(seq 100); do [[ -S $socket ]] && break; sleep 0.05; done
munge --socket="$socket" -n | unmunge --socket="$socket" >/dev/null

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
host=$(hostname -s)
cpus=$(nproc)
export SLURM_CONF="$work/etc/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=auvtune-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
MinJobAge=4
ReturnToService=2
MpiDefault=none
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
/usr/sbin/slurmctld -D -i -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
/usr/sbin/slurmd -D -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 300); do
  state=$(sinfo -h -o %T 2>/dev/null || true)
  [[ $state == idle ]] && break
  sleep 0.1
done
[[ $state == idle ]] || { echo "test_slurm: the node did not come up (state '$state')" >&2; exit 1; }
t_up=$(elapsed "$t")

# --- 3. The sweep: submitted as an 8-task array, merged, compared with a local run ---------
cat >"$work/spec.json" <<'SPEC'
{
  "name": "slurm-test",
  "scenario": "paper-table4",
  "set": {"scenario.duration": 10,
          "scenario.schedule": [{"t": 0, "u": 0.4}, {"t": 2, "u": 0.4, "theta_deg": -20, "psi_deg": 20},
                                {"t": 6, "u": 0.4, "theta_deg": 30, "psi_deg": -10}]},
  "parameters": [
    {"path": "controller", "values": ["pid", "adaptive"]},
    {"name": "damping", "paths": ["vehicle.damping_quadratic", "vehicle.damping_linear"],
     "distribution": {"kind": "relative", "percent": 50}}
  ],
  "samples": 20, "seed": 8, "paired": true
}
SPEC
t=$(now)
"$bin" sweep slurm "$work/spec.json" --shards 8 --out "$work/sweep" --partition test --time 10 >/dev/null
grep -q -- "--array=0-7" "$work/sweep/sweep.sbatch"
sbatch --wait "$work/sweep/sweep.sbatch" >"$work/log/sbatch.out"
t_array=$(elapsed "$t")
# sbatch --wait says 0 whatever the tasks did: every shard must have finished, with its log.
for k in $(seq 0 7); do
  f=$(printf "%s/sweep/shards/shard-%04d.jsonl" "$work" "$k")
  [[ -s $f ]] && tail -n 1 "$f" | grep -q '"complete":true' ||
    { echo "test_slurm: shard $k did not finish ($f)" >&2; cat "$work/sweep/logs/shard-$k.out" >&2 || true; exit 1; }
  grep -q "^shard $k of 8: 5 runs" "$work/sweep/logs/shard-$k.out" ||
    { echo "test_slurm: shard $k's log is not what run-shard prints" >&2; exit 1; }
done
"$bin" sweep merge "$work/sweep" >/dev/null
"$bin" sweep run "$work/spec.json" --out "$work/local" >/dev/null
strip() { sed -E 's/,"timing":\{[^}]*\}//g' "$1"; }
if ! cmp -s <(strip "$work/sweep/results.jsonl") <(strip "$work/local/results.jsonl"); then
  echo "test_slurm: the merged results differ from the local run" >&2
  diff <(strip "$work/sweep/results.jsonl") <(strip "$work/local/results.jsonl") | head >&2
  exit 1
fi
cmp "$work/sweep/summary.csv" "$work/local/summary.csv"
[[ $(wc -l <"$work/local/results.jsonl") -eq 41 ]]

echo "test_slurm: ok: 40 runs as an 8-task array on $host equal a local run; install ${t_install} s," \
     "bring-up ${t_up} s, array ${t_array} s, total $(elapsed "$t_all") s"
