#!/usr/bin/python3
"""The whole paper report (issue 5, "Performance": under 3 s on this machine).

`auvtune report` of paper-table4 with both controllers (two 50 s runs at 1 kHz, Figs. 5 to 7
overlaid, 18 scene snapshots, index.html, report.md) timed as a whole process, and beside it
`auvtune snapshot` of one 1280x720 frame and `auvtune run` of the same run, so the ratio shows
what the pictures add. Median of 5 each, DISPLAY unset. Prints a markdown table.

usage: bench/report_bench.py [path/to/auvtune]
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def median_wall(cmd, env):
    times = []
    for _ in range(5):
        t0 = time.monotonic()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
        times.append(time.monotonic() - t0)
    return sorted(times)[2]


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "auvtune"))
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    work = tempfile.mkdtemp(prefix="auvtune-report-bench-")
    try:
        rep = os.path.join(work, "report")
        t_report = median_wall([binary, "report", "--scenario", "paper-table4", "--out", rep], env)
        t_snap = median_wall([binary, "snapshot", "--scenario", "paper-table4", "--controller", "pid",
                              "--t", "25", "--out", os.path.join(work, "snap")], env)
        t_run = median_wall([binary, "run", "--scenario", "paper-table4", "--controller", "pid"], env)
        size = sum(os.path.getsize(os.path.join(rep, f)) for f in os.listdir(rep))
        print("| figure | median of 5 |")
        print("|---|---|")
        print("| auvtune report, paper-table4, both controllers (target < 3 s) | %.2f s |" % t_report)
        print("| auvtune snapshot, one 1280x720 frame after a paper run | %.3f s |" % t_snap)
        print("| auvtune run, the same paper run alone | %.3f s |" % t_run)
        print("| report folder | %d files, %.1f MB |" % (len(os.listdir(rep)), size / 1e6))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
