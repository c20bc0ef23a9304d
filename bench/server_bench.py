#!/usr/bin/env python3
"""Whole-process figures of `auvtune serve` (issue 3 "Performance"), standard library only.

    /usr/bin/python3 bench/server_bench.py build/auvtune

1. 50 WebSocket clients for 10 s at 1x: batches per second per client, missed deadlines, lag.
2. A stalled client (connects, never reads): the I/O thread's fan-out cost per batch with and
   without it, and the simulation thread's hand-off cost (the publish itself).
3. Ack latency of 200 commands over one WebSocket on loopback.
4. 100 experiments of the paper scenario: time from the first POST until all are persisted.
Prints a Markdown table; the machine is shared, so read the ratios.
"""
import os
import socket
import statistics
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "server"))
from auvtune_testlib import ServerProc, WSClient  # noqa: E402


def health(srv):
    return srv.health()


def reader(srv, stop, counts, i, clock=None):
    ws = srv.ws()
    ws.recv_json()  # hello
    n = 0
    while not stop.is_set():
        try:
            m = ws.recv_json(timeout=2.0)
        except Exception:
            break
        if m.get("type") == "state":
            n += 1
            if clock is not None and m["t"]:
                clock.append((time.monotonic(), m["t"][-1]))
    counts[i] = n
    ws.close_socket()


def fanout(srv, seconds):
    h0 = health(srv)["publish"]
    time.sleep(seconds)
    h1 = health(srv)["publish"]
    n = h1["batches"] - h0["batches"]
    total = h1["broadcast_us_mean"] * h1["batches"] - h0["broadcast_us_mean"] * h0["batches"]
    return total / max(n, 1), h1


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("AUVTUNE_BIN", "build/auvtune")
    rows = []
    srv = ServerProc(binary)
    srv.start()
    try:
        # 1. fifty readers at 1x
        stop, counts, threads, clock = threading.Event(), [0] * 50, [], []
        for i in range(50):
            t = threading.Thread(target=reader, args=(srv, stop, counts, i, clock if i == 0 else None),
                                 daemon=True)
            t.start()
            threads.append(t)
        time.sleep(1.0)
        h0, w0 = health(srv), time.monotonic()
        time.sleep(10.0)
        h1, w1 = health(srv), time.monotonic()
        stop.set()
        for t in threads:
            t.join()
        # Simulated time against the receiver's clock, first and last batch of the window.
        window = [c for c in clock if w0 <= c[0] <= w1]
        (wa, ta), (wb, tb) = window[0], window[-1]
        per_client = [c / 11.0 for c in counts]
        rows.append(("50 clients, 10 s at 1x: simulated / wall time", f"{(tb - ta) / (wb - wa):.4f}"))
        rows.append(("50 clients: missed deadlines (lag > 20 ms)",
                     str(h1["sim"]["missed_deadlines"] - h0["sim"]["missed_deadlines"])))
        rows.append(("50 clients: worst lag behind the clock", f"{1e3 * h1['sim']['max_lag_s']:.1f} ms"))
        rows.append(("50 clients: batches/s per client, min / median",
                     f"{min(per_client):.1f} / {statistics.median(per_client):.1f}"))

        # 2. stalled client
        stop, counts = threading.Event(), [0] * 3
        threads = [threading.Thread(target=reader, args=(srv, stop, counts, i), daemon=True) for i in range(3)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        base_us, _ = fanout(srv, 5.0)
        stalled = WSClient("127.0.0.1", srv.port, rcvbuf=4096)
        time.sleep(2.0)  # let its socket buffers fill
        stalled_us, h = fanout(srv, 5.0)
        stop.set()
        for t in threads:
            t.join()
        stalled.close_socket()
        rows.append(("fan-out per batch, 3 readers", f"{base_us:.1f} us"))
        rows.append(("fan-out per batch, 3 readers + 1 stalled", f"{stalled_us:.1f} us"))
        rows.append(("added by the stalled client", f"{stalled_us - base_us:.1f} us"))
        rows.append(("simulation-thread hand-off per batch, mean / max",
                     f"{h['handoff_us_mean']:.1f} / {h['handoff_us_max']:.1f} us"))

        # 3. ack latency
        ws = srv.ws()
        ws.recv_json()
        lat = []
        for i in range(200):
            t0 = time.perf_counter()
            ws.send_json({"type": "ping", "id": i})
            while True:
                m = ws.recv_json()
                if m.get("type") == "ack" and m.get("id") == i:
                    break
            lat.append(1e3 * (time.perf_counter() - t0))
        ws.close_socket()
        lat.sort()
        rows.append(("command ack latency, median / p99 / max",
                     f"{lat[100]:.2f} / {lat[197]:.2f} / {lat[-1]:.2f} ms"))

        # 4. a hundred experiments
        t0 = time.monotonic()
        ids = [srv.post("/api/experiments", {"scenario": "paper-table4", "controller": "pid" if i % 2 else "adaptive"}).json["id"]
               for i in range(100)]
        while True:
            ex = srv.get("/api/experiments").json["experiments"]
            mine = [e for e in ex if e["id"] in set(ids)]
            if all(e["status"] not in ("queued", "running") for e in mine):
                break
            time.sleep(0.02)
        dt = time.monotonic() - t0
        done = sum(e["status"] == "done" for e in mine)
        rows.append(("100 paper experiments, posted to persisted", f"{dt:.2f} s ({done} done)"))
    finally:
        srv.stop()

    print("| figure | measured |")
    print("|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()
