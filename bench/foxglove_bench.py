#!/usr/bin/env python3
"""What the Foxglove endpoint costs `auvtune serve` (issue 15 "Performance"), stdlib only.

    /usr/bin/python3 bench/foxglove_bench.py build/auvtune [SECONDS]

The live paper scenario at 1x, measured over SECONDS (default 20) in three phases on one server:
  idle       no client at all
  /ws x1     one own-protocol client (the dashboard's load, the usual baseline)
  foxglove   the same, plus 10 Foxglove clients subscribed to /auv/state, /auv/setpoint and /tf
             at the default 100 Hz (400 data frames and 50 time frames a second each)
For each: the server process's CPU (utime + stime from /proc, in % of one core), the
simulation's missed deadlines and worst lag (GET /api/health), the Foxglove fan-out's cost per
batch on the I/O thread, and the frames the clients received. The clients run in this process
(their CPU is not the server's). The machine is shared: read the differences, run it twice.
"""
import json
import os
import struct
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "server"))
from auvtune_testlib import ServerProc, WSClient  # noqa: E402

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # utime, stime


def own_reader(srv, stop, counts):
    ws = srv.ws()
    ws.recv_json()  # hello
    n = 0
    while not stop.is_set():
        try:
            m = ws.recv_json(timeout=2.0)
        except Exception:
            break
        n += m.get("type") == "state"
    counts.append(n)
    ws.close_socket()


def foxglove_reader(port, stop, counts, ready):
    ws = WSClient("127.0.0.1", port, path="/foxglove", headers={"Sec-WebSocket-Protocol": "foxglove.websocket.v1"})
    ws.recv_json()  # serverInfo
    channels = ws.recv_json()["channels"]
    ids = {c["topic"]: c["id"] for c in channels}
    ws.send_json({"op": "subscribe", "subscriptions": [
        {"id": i, "channelId": ids[t]} for i, t in enumerate(["/auv/state", "/auv/setpoint", "/tf"])]})
    ready.release()
    data = times = 0
    while not stop.is_set():
        try:
            op, payload = ws.recv_message(timeout=2.0)
        except Exception:
            break
        if op == WSClient.OP_BIN and payload[0] == 1:
            data += 1
        elif op == WSClient.OP_BIN and payload[0] == 2:
            times += 1
    counts.append((data, times))
    ws.close_socket()


def measure(srv, seconds):
    h0 = srv.health()
    c0, w0 = cpu_s(srv.proc.pid), time.monotonic()
    time.sleep(seconds)
    c1, w1 = cpu_s(srv.proc.pid), time.monotonic()
    h1 = srv.health()
    return {
        "cpu_pct": 100.0 * (c1 - c0) / (w1 - w0),
        "missed": h1["sim"]["missed_deadlines"] - h0["sim"]["missed_deadlines"],
        "max_lag_ms": 1e3 * h1["sim"]["max_lag_s"],
        "fanout_us_mean": h1.get("foxglove", {}).get("fanout_us_mean", 0.0),
        "fanout_us_max": h1.get("foxglove", {}).get("fanout_us_max", 0.0),
        "wall_s": w1 - w0,
    }


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("AUVTUNE_BIN", "build/auvtune"))
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
    srv = ServerProc(binary, args=["--scenario", "paper-table4"])
    srv.start()
    rows = []
    try:
        time.sleep(1.0)
        rows.append(("idle", measure(srv, seconds), None))

        stop_own, own_counts = threading.Event(), []
        own = threading.Thread(target=own_reader, args=(srv, stop_own, own_counts))
        own.start()
        time.sleep(1.0)
        rows.append(("/ws x1", measure(srv, seconds), None))

        stop_fg, fg_counts, ready = threading.Event(), [], threading.Semaphore(0)
        clients = [threading.Thread(target=foxglove_reader, args=(srv.port, stop_fg, fg_counts, ready))
                   for _ in range(10)]
        for c in clients:
            c.start()
        for _ in clients:
            ready.acquire()
        time.sleep(1.0)
        t0 = time.monotonic()
        m = measure(srv, seconds)
        stop_fg.set()
        for c in clients:
            c.join()
        elapsed = time.monotonic() - t0
        rows.append(("/ws x1 + foxglove x10", m, (fg_counts, elapsed)))
        stop_own.set()
        own.join()
    finally:
        srv.stop()

    print("| phase | server CPU (% of a core) | missed deadlines | worst lag (ms) | fan-out per batch (us, mean / max) | frames per client per s |")
    print("|---|---|---|---|---|---|")
    for name, m, fg in rows:
        frames = ""
        if fg:
            counts, elapsed = fg
            frames = "%.0f data + %.0f time" % (sum(c[0] for c in counts) / len(counts) / elapsed,
                                                 sum(c[1] for c in counts) / len(counts) / elapsed)
        fan = "%.1f / %.1f" % (m["fanout_us_mean"], m["fanout_us_max"]) if fg else "-"
        print("| %s | %.1f | %d | %.2f | %s | %s |" % (name, m["cpu_pct"], m["missed"], m["max_lag_ms"], fan, frames))
    base, with_fg = rows[1][1]["cpu_pct"], rows[2][1]["cpu_pct"]
    print("\nadded by 10 Foxglove clients: %+.1f %% of a core (%d missed deadlines)" % (
        with_fg - base, rows[2][1]["missed"]))


if __name__ == "__main__":
    main()
