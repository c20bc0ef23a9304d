#!/usr/bin/python3
"""What an MCAP recording adds to a paper run (issue 15, "Performance": less than 20 % of
`auvtune run`'s wall time).

`auvtune run --scenario paper-table4 --controller pid` (50 s at 1 kHz: 50,000 samples) timed as
a whole process, with the CSV and without, each with no recording, with `--mcap` (zstd) and with
`--mcap --mcap-compression none`. The variants take turns, N rounds (default 5), so that a change
in the machine's load falls on all of them; the table gives the median wall time, the median CPU
time (user + sys, which a second core does not hide) and the ratios to the same run without
`--mcap`, and the files' sizes. Compare ratios within one invocation: the machine is shared.

With --instructions it also counts the instructions of `run --csv`, `run --csv --mcap`, `run`
and `run --mcap` under valgrind's callgrind, per thread: the main thread (simulation, CSV, the
copy of each sample into the recording's batch, the file's start and end) and the recording
thread (`auvtune-mcap`: encoding, CRC, zstd, the file). Unlike the times these counts do not
depend on the machine's load; they tell whether the recording thread has less work than the
main thread, i.e. whether it can hide beside the run on a second core. (Some minutes: callgrind
runs ~50x slower.)

usage: bench/mcap_bench.py [path/to/auvtune] [N] [--instructions]   (prints markdown tables)
"""
import glob
import re
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def timed(cmd):
    """(wall s, CPU s) of one process."""
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit("failed: %s" % " ".join(cmd))
    return wall, usage.ru_utime + usage.ru_stime


def instructions(cmd, work):
    """Instructions per thread of one process under callgrind: [main, other threads...]."""
    out = os.path.join(work, "callgrind.out")
    for f in glob.glob(out + "*"):
        os.remove(f)
    subprocess.run(["valgrind", "--tool=callgrind", "--separate-threads=yes",
                    "--callgrind-out-file=" + out] + cmd,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    counts = {}
    for f in glob.glob(out + "-*"):
        with open(f) as fh:
            text = fh.read()
        thread = int(re.search(r"^thread: (\d+)", text, re.M).group(1))
        counts[thread] = int(re.search(r"^summary: (\d+)", text, re.M).group(1))
    return [counts[k] for k in sorted(counts)]


def instruction_rows(variants, work):
    return [(name, instructions(cmd, work)) for name, cmd in variants]


def instruction_table(counted):
    rows = dict(counted)
    print("| instructions (callgrind), paper-table4, pid | main thread | recording thread | total | total vs. without --mcap |")
    print("|---|---|---|---|---|")
    for name, _ in counted:
        t = rows[name]
        ref = rows["run --csv" if "--csv" in name else "run"]
        rel = "" if t is ref else "%+.0f %%" % (100 * (sum(t) / sum(ref) - 1))
        rec = "%.2f G" % (sum(t[1:]) / 1e9) if len(t) > 1 else ""
        print("| `%s` | %.2f G | %s | %.2f G | %s |" % (name, t[0] / 1e9, rec, sum(t) / 1e9, rel))
    print()


def main():
    args = [a for a in sys.argv[1:] if a != "--instructions"]
    count_instructions = len(args) < len(sys.argv) - 1
    binary = os.path.abspath(args[0] if args else os.path.join(HERE, "..", "build", "auvtune"))
    rounds = int(args[1]) if len(args) > 1 else 5
    work = tempfile.mkdtemp(prefix="auvtune-mcap-bench-")
    try:
        base = [binary, "run", "--scenario", "paper-table4", "--controller", "pid"]
        csv = ["--csv", os.path.join(work, "run.csv")]
        zstd = ["--mcap", os.path.join(work, "zstd.mcap")]
        none = ["--mcap", os.path.join(work, "none.mcap"), "--mcap-compression", "none"]
        variants = [
            ("run --csv", base + csv),
            ("run --csv --mcap (zstd)", base + csv + zstd),
            ("run --csv --mcap --mcap-compression none", base + csv + none),
            ("run", base),
            ("run --mcap (zstd)", base + zstd),
            ("run --mcap --mcap-compression none", base + none),
        ]
        times = {name: [] for name, _ in variants}
        timed(base + csv + zstd)  # warm the page cache and the binary
        for _ in range(rounds):
            for name, cmd in variants:
                times[name].append(timed(cmd))
        med = {n: (statistics.median(w for w, _ in t), statistics.median(c for _, c in t)) for n, t in times.items()}
        size = {k: os.path.getsize(os.path.join(work, k)) for k in ("run.csv", "zstd.mcap", "none.mcap")}
        load = os.getloadavg()
        counted = instruction_rows([v for v in variants if "none" not in v[0]], work) if count_instructions else None
    finally:
        shutil.rmtree(work, ignore_errors=True)

    print("| %s (median of %d, %d cores, load %.1f) | wall | CPU | wall vs. without --mcap | CPU vs. without |" % (
        "paper-table4, pid, 50,000 samples", rounds, os.cpu_count(), load[0]))
    print("|---|---|---|---|---|")
    for name, _ in variants:
        ref = "run --csv" if "--csv" in name else "run"
        w, c = med[name]
        rw, rc = med[ref]
        rel = "" if name == ref else "%+.0f %%" % (100 * (w / rw - 1))
        relc = "" if name == ref else "%+.0f %%" % (100 * (c / rc - 1))
        print("| `%s` | %.3f s | %.3f s | %s | %s |" % (name, w, c, rel, relc))
    print()
    print("| file | size |")
    print("|---|---|")
    for k, label in (("run.csv", "the CSV"), ("zstd.mcap", "MCAP, zstd"), ("none.mcap", "MCAP, none")):
        print("| %s | %.1f MB |" % (label, size[k] / 1e6))
    if counted:
        print()
        instruction_table(counted)


if __name__ == "__main__":
    main()
