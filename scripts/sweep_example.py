#!/usr/bin/env python3
"""Posts a PID gain sweep to a running `auvtune serve` and prints its metrics table.

Standard library only. Usage: scripts/sweep_example.py [http://127.0.0.1:8080]
"""
import json
import sys
import time
import urllib.request

BASE = sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8080"


def call(method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(BASE + path, data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req) as resp:
        return json.load(resp)


def main():
    runs = {}
    for kp in (30, 45, 60, 90, 120):
        for ki in (0, 5, 10):
            body = {"scenario": "paper-table4", "controller": "pid",
                    "overrides": {"controllers.pid.kp": [kp, kp, 0.75 * kp],
                                  "controllers.pid.ki": [ki, ki, ki / 2]}}
            runs[call("POST", "/api/experiments", body)["id"]] = (kp, ki)
    while True:
        states = {i: call("GET", f"/api/experiments/{i}")["status"] for i in runs}
        if all(s not in ("queued", "running") for s in states.values()):
            break
        time.sleep(0.2)
    print("| kp | ki | status | settled 2 % | mean 2 % settling (s) | IAE (deg s) |")
    print("|---|---|---|---|---|---|")
    for i, (kp, ki) in runs.items():
        e = call("GET", f"/api/experiments/{i}")
        segs = [s for s in (e["metrics"] or {}).get("segments", []) if s["max_overshoot_pct"] is not None]
        settled = [s["settling_2pct_s"] for s in segs if s["settling_2pct_s"] is not None]
        mean = f"{sum(settled) / len(settled):.2f}" if settled else "-"
        iae = e["metrics"]["run"]["geodesic_iae_deg_s"] if e["metrics"] else float("nan")
        print(f"| {kp} | {ki} | {e['status']} | {len(settled)}/{len(segs)} | {mean} | {iae:.1f} |")


if __name__ == "__main__":
    main()
