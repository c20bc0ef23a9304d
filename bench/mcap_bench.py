#!/usr/bin/python3
"""What an MCAP recording adds to a paper run (issue 15, "Performance": less than 20 % of
`auvtune run`'s wall time).

`auvtune run --scenario paper-table4 --controller pid` (50 s at 1 kHz: 50,000 samples) timed as
a whole process, with the CSV and without, each with no recording, with `--mcap` (zstd) and with
`--mcap --mcap-compression none`. The variants take turns, N rounds (default 5), so that a change
in the machine's load falls on all of them; the table gives the median wall time, the median CPU
time (user + sys, which a second core does not hide) and the ratios to the same run without
`--mcap`, and the files' sizes. Compare ratios within one invocation: the machine is shared.

usage: bench/mcap_bench.py [path/to/auvtune] [N]     (prints a markdown table)
"""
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


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "auvtune"))
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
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
    finally:
        shutil.rmtree(work, ignore_errors=True)

    print("| %s (median of %d, %d cores) | wall | CPU | wall vs. without --mcap | CPU vs. without |" % (
        "paper-table4, pid, 50,000 samples", rounds, os.cpu_count()))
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


if __name__ == "__main__":
    main()
