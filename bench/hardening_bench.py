#!/usr/bin/env python3
"""What hostile or careless requests cost `auvtune serve` (issue 10), standard library only.

    /usr/bin/python3 bench/hardening_bench.py build/auvtune

1. A 50 KB nested experiment body (took 13 s and 1.9 GB when it was pretty-printed before it
   was validated) and a 200 KB one of 100,000 levels (killed the process): time to the answer.
2. The live simulation for 10 s with the paper's schedule and with the largest one accepted
   (1000 rows; a 20,000-row one used to miss 40 deadlines a second): missed deadlines, batches/s.
3. The report of a 2,000 s experiment (3.6 GB and 28 s when it kept every sample): time and the
   server's RSS growth, then the cached second request.
Prints a Markdown table; the machine is shared, so read the ratios.
"""
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "server"))
from auvtune_testlib import ServerProc  # noqa: E402


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def timed(fn, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = fn()
        ts.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(ts), max(ts), r


def live_window(srv, seconds):
    h0 = srv.health()
    time.sleep(seconds)
    h1 = srv.health()
    missed = h1["sim"]["missed_deadlines"] - h0["sim"]["missed_deadlines"]
    rate = (h1["publish"]["batches"] - h0["publish"]["batches"]) / seconds
    return missed, rate


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("AUVTUNE_BIN", "build/auvtune"))
    rows = []
    srv = ServerProc(binary, args=["--workers", "1"])
    srv.start()
    try:
        body = (b'{"scenario": "paper-table4", "overrides": {"controllers.pid.kp": ' +
                b"[" * 25000 + b"]" * 25000 + b"}}")
        med, worst, r = timed(lambda: srv.post("/api/experiments", raw_body=body), 20)
        rows.append(("50 KB nested experiment body: answer (%d), median / max" % r.status,
                     f"{med:.2f} / {worst:.2f} ms"))
        deep = b"[" * 100000 + b"]" * 100000
        med, worst, r = timed(lambda: srv.post("/api/sim/pause", raw_body=deep), 20)
        rows.append(("100,000 levels on /api/sim/pause: answer (%d), median / max" % r.status,
                     f"{med:.2f} / {worst:.2f} ms"))

        missed, rate = live_window(srv, 10.0)
        rows.append(("paper schedule, 10 s: missed deadlines, batches/s", f"{missed}, {rate:.1f}"))
        sched = [{"t": 0.05 * i, "theta_deg": (i % 7) - 3} for i in range(1000)]
        srv.put("/api/schedule", {"schedule": sched})
        missed, rate = live_window(srv, 10.0)
        rows.append(("1000-row schedule, 10 s: missed deadlines, batches/s", f"{missed}, {rate:.1f}"))

        r = srv.post("/api/experiments", {"scenario": "paper-table4",
                                          "overrides": {"scenario.duration": 2000}, "timeseries_rate_hz": 10})
        eid = r.json["id"]
        while srv.get("/api/experiments/" + eid).json["status"] in ("queued", "running"):
            time.sleep(0.1)
        rss0 = rss_mb(srv.proc.pid)
        t0 = time.perf_counter()
        r = srv.get("/api/experiments/%s/report" % eid, timeout=300)
        first = time.perf_counter() - t0
        rss1 = rss_mb(srv.proc.pid)
        t0 = time.perf_counter()
        r2 = srv.get("/api/experiments/%s/report" % eid, timeout=300)
        second = time.perf_counter() - t0
        rows.append(("report of a 2,000 s run: first (%d, %.1f MB)" % (r.status, len(r.body) / 1e6),
                     f"{first:.2f} s, RSS +{rss1 - rss0:.0f} MB"))
        rows.append(("the same report again (%d, cached)" % r2.status, f"{1e3 * second:.1f} ms"))
    finally:
        srv.stop()

    print("| figure | measured |")
    print("|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()
