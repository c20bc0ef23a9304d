#!/usr/bin/python3
"""End-to-end test of an experiment's MCAP recording (issue 15; PROTOCOL.md "Experiments"):
run.mcap in the experiment's folder and GET /api/experiments/{id}/run.mcap.

Usage: /usr/bin/python3 tests/server/test_mcap_routes.py PATH/TO/auvtune [unittest options]
   or: AUVTUNE_BIN=PATH/TO/auvtune /usr/bin/python3 tests/server/test_mcap_routes.py

Standard library only: the file's summary is read here by the MCAP specification's layout (the
footer, the summary records); tests/mcap/check_mcap.mjs reads recordings with Foxglove's readers.
"""

import json
import os
import struct
import sys
import time
import unittest
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import binary_from_argv, ServerProc  # noqa: E402

BIN = None
MAGIC = b"\x89MCAP0\r\n"


def wait_for(pred, timeout, interval=0.05, what="condition"):
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError("timed out after %.1f s waiting for %s" % (timeout, what))
        time.sleep(interval)


def mcap_string(b, at):
    (n,) = struct.unpack_from("<I", b, at)
    return b[at + 4:at + 4 + n].decode(), at + 4 + n


def mcap_summary(data):
    """(topics by channel id, message count by channel id, summary CRC ok) from the summary."""
    assert data[:8] == MAGIC and data[-8:] == MAGIC
    footer = len(data) - 8 - (1 + 8 + 20)
    op, length, summary_start, summary_offset_start, crc = struct.unpack_from("<BQQQI", data, footer)
    assert (op, length) == (0x02, 20)
    crc_ok = zlib.crc32(data[summary_start:footer + 1 + 8 + 16]) == crc
    topics, counts = {}, {}
    at = summary_start
    while at < summary_offset_start:
        op, n = struct.unpack_from("<BQ", data, at)
        body = at + 9
        if op == 0x04:  # Channel
            cid, _schema = struct.unpack_from("<HH", data, body)
            topics[cid], _ = mcap_string(data, body + 4)
        elif op == 0x0B:  # Statistics: the per-channel counts at its end
            (map_len,) = struct.unpack_from("<I", data, body + 8 + 2 + 4 * 4 + 16)
            m = body + 8 + 2 + 4 * 4 + 16 + 4
            for k in range(map_len // 10):
                cid, c = struct.unpack_from("<HQ", data, m + 10 * k)
                counts[cid] = c
        at = body + n
    return topics, counts, crc_ok


class McapRouteTests(unittest.TestCase):
    def setUp(self):
        self.s = ServerProc(BIN)
        self.s.start()

    def tearDown(self):
        self.s.stop()
        if not os.environ.get("AUVTUNE_KEEP_DATA"):
            self.s.remove_dirs()

    def test_run_mcap_beside_the_csv(self):
        r = self.s.post("/api/experiments", {"scenario": "paper-table4", "controller": "pid",
                                             "timeseries_rate_hz": 100})
        self.assertEqual(r.status, 202, r.describe())
        eid = r.json["id"]
        # Not yet: 404 while queued or running, as for the CSV.
        early = self.s.get("/api/experiments/%s/run.mcap" % eid)
        self.assertIn(early.status, (200, 404), early.describe())
        wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] == "done", 60, what="the run")

        r = self.s.get("/api/experiments/%s/run.mcap" % eid)
        self.assertEqual(r.status, 200, r.describe())
        self.assertEqual(r.header("Content-Type"), "application/octet-stream")
        self.assertIn('filename="%s.mcap"' % eid, r.header("Content-Disposition") or "")
        folder = os.path.join(self.s.data_dir, "experiments", eid)
        with open(os.path.join(folder, "run.mcap"), "rb") as f:
            self.assertEqual(f.read(), r.body, "the folder's file, whole")
        self.assertEqual(sorted(os.listdir(folder)),
                         ["config.json", "request.json", "result.json", "run.mcap", "status.json",
                          "timeseries.csv"], "no temporary left")

        topics, counts, crc_ok = mcap_summary(r.body)
        self.assertTrue(crc_ok, "summary CRC")
        self.assertEqual(sorted(topics.values()),
                         sorted(["/auv/state", "/auv/setpoint", "/auv/metrics", "/auv/events", "/tf",
                                 "/scene"]))
        rows = len(self.s.get("/api/experiments/%s/timeseries.csv" % eid).body.decode().splitlines()) - 1
        self.assertEqual(rows, 5000)
        by_topic = {topics[c]: n for c, n in counts.items()}
        self.assertEqual(by_topic["/auv/state"], rows, "a state message per CSV row")
        self.assertEqual(by_topic["/tf"], 2 * rows)
        self.assertEqual(by_topic["/auv/metrics"], 10)
        self.assertEqual(by_topic["/scene"], 1)
        result = self.s.get("/api/experiments/" + eid).json
        self.assertEqual(len(result["metrics"]["segments"]), 10)

        # Unknown ids: 404, never a path.
        for path in ("/api/experiments/nope/run.mcap", "/api/experiments/%s/run.mcap" % (eid + "x"),
                     "/api/experiments/..%2f..%2ftoken/run.mcap"):
            with self.subTest(path=path):
                self.assertEqual(self.s.get(path).status, 404)
        # Deleted with the experiment.
        self.assertEqual(self.s.delete("/api/experiments/" + eid).status, 200)
        self.assertEqual(self.s.get("/api/experiments/%s/run.mcap" % eid).status, 404)
        self.assertFalse(os.path.exists(folder))

    def test_cancelled_run_leaves_no_recording(self):
        r = self.s.post("/api/experiments", {"scenario": "paper-table4", "timeseries_rate_hz": 1000,
                                             "overrides": {"scenario.duration": 500}})
        self.assertEqual(r.status, 202, r.describe())
        eid = r.json["id"]
        wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] == "running", 30, 0.01, "running")
        self.assertIn(self.s.post("/api/experiments/%s/cancel" % eid).status, (200, 202))
        wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] == "cancelled", 30, what="cancel")
        folder = os.path.join(self.s.data_dir, "experiments", eid)
        wait_for(lambda: not any(".tmp-" in n for n in os.listdir(folder)), 10, what="the temporary removed")
        self.assertNotIn("run.mcap", os.listdir(folder))
        self.assertEqual(self.s.get("/api/experiments/%s/run.mcap" % eid).status, 404)


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_mcap_routes.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
