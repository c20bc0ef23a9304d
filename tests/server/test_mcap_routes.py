#!/usr/bin/python3
"""End-to-end tests of the server's MCAP recordings (issue 15; PROTOCOL.md "Experiments" and
"Recordings"): run.mcap in an experiment's folder and GET /api/experiments/{id}/run.mcap; the
live recording's start, stop, list and download, and what a kill -9 leaves of it.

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
from auvtune_testlib import binary_from_argv, ServerProc, wait_for  # noqa: E402

BIN = None
MAGIC = b"\x89MCAP0\r\n"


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


def mcap_records(data, at=8):
    """The records of an MCAP byte string from `at` on, up to its last whole one:
    [(opcode, offset, content)]."""
    out = []
    while at + 9 <= len(data):
        op, n = struct.unpack_from("<BQ", data, at)
        if at + 9 + n > len(data):
            break
        out.append((op, at, data[at + 9:at + 9 + n]))
        at += 9 + n
    return out


def chunk_records(content):
    """The records inside an uncompressed chunk, its CRC checked."""
    _start, _end, size, crc = struct.unpack_from("<QQQI", content, 0)
    comp, at = mcap_string(content, 28)
    assert comp == "", comp
    (n,) = struct.unpack_from("<Q", content, at)
    records = content[at + 8:at + 8 + n]
    assert len(records) == size and zlib.crc32(records) == crc, "chunk CRC"
    return mcap_records(records, 0)


class LiveRecordingTests(unittest.TestCase):
    """POST /api/recording/start and /stop, GET /api/recordings and the files."""

    def start_server(self, data_dir=None):
        s = ServerProc(BIN, data_dir=data_dir)
        s.start()
        self.addCleanup(self._stop, s)
        return s

    def _stop(self, s):
        s.stop()
        if not os.environ.get("AUVTUNE_KEEP_DATA"):
            s.remove_dirs()

    def test_start_switch_stop_download(self):
        s = self.start_server()
        r = s.post("/api/recording/start", {"compression": "zstd"})
        self.assertEqual(r.status, 200, r.describe())
        rid = r.json["id"]
        self.assertEqual(r.json["status"], "recording")
        self.assertEqual(s.post("/api/recording/start").status, 409, "one at a time")
        lst = s.get("/api/recordings").json
        self.assertEqual(lst["recording"], rid)
        self.assertEqual(s.get("/api/recordings/%s/recording.mcap" % rid).status, 404, "not while under way")
        time.sleep(0.7)
        self.assertEqual(s.put("/api/controller", {"controller": "adaptive"}).status, 200)
        time.sleep(0.7)
        r = s.post("/api/recording/stop")
        self.assertEqual(r.status, 200, r.describe())
        self.assertEqual(r.json["id"], rid)
        self.assertGreater(r.json["messages"], 100)
        self.assertEqual(s.post("/api/recording/stop").status, 409, "none under way")
        lst = s.get("/api/recordings").json
        self.assertIsNone(lst["recording"])
        self.assertEqual([(e["id"], e["status"]) for e in lst["recordings"]], [(rid, "done")])
        self.assertEqual(lst["recordings"][0]["bytes"], r.json["bytes"])

        f = s.get("/api/recordings/%s/recording.mcap" % rid)
        self.assertEqual(f.status, 200, f.describe())
        self.assertEqual(f.header("Content-Type"), "application/octet-stream")
        with open(os.path.join(s.data_dir, "recordings", rid + ".mcap"), "rb") as fh:
            self.assertEqual(fh.read(), f.body)
        topics, counts, crc_ok = mcap_summary(f.body)
        self.assertTrue(crc_ok)
        self.assertEqual(sorted(topics.values()),
                         sorted(["/auv/state", "/auv/setpoint", "/auv/metrics", "/auv/theta_hat",
                                 "/auv/thrusters", "/auv/events", "/tf", "/scene"]),
                         "a live recording has every channel")
        by_topic = {topics[c]: n for c, n in counts.items()}
        self.assertGreater(by_topic["/auv/state"], 500, "about a second at 1 kHz")
        self.assertEqual(by_topic["/tf"], 2 * by_topic["/auv/state"])
        self.assertGreater(by_topic["/auv/theta_hat"], 100, "after the switch to adaptive")
        self.assertLess(by_topic["/auv/theta_hat"], by_topic["/auv/state"], "not before it")
        self.assertGreaterEqual(by_topic["/auv/events"], 1, "the set_controller command")
        self.assertGreaterEqual(by_topic["/auv/metrics"], 1, "the running segment at the stop")
        self.assertEqual(by_topic["/scene"], 1)
        for path in ("/api/recordings/nope/recording.mcap", "/api/recordings/..%2f..%2ftoken/recording.mcap"):
            self.assertEqual(s.get(path).status, 404)
        e = s.post("/api/recording/start", {"compression": "lz4"})
        self.assertEqual(e.status, 422, e.describe())
        self.assertEqual(e.json["error"]["field"], "compression")
        self.assertEqual(s.post("/api/recording/start", {"compresion": "zstd"}).status, 422)

    def test_kill9_leaves_a_partial_recording_readable_to_its_last_chunk(self):
        s = self.start_server()
        r = s.post("/api/recording/start", {"compression": "none"})
        self.assertEqual(r.status, 200, r.describe())
        rid = r.json["id"]
        folder = os.path.join(s.data_dir, "recordings")

        def tmp_size():
            names = [n for n in os.listdir(folder) if n.startswith("." + rid) and ".tmp-" in n]
            return os.path.getsize(os.path.join(folder, names[0])) if names else 0
        wait_for(lambda: tmp_size() > 3 << 20, 30, 0.05, "three chunks on disk")
        s.kill9()
        s2 = self.start_server(data_dir=s.data_dir)
        lst = s2.get("/api/recordings").json
        self.assertEqual([(e["id"], e["status"]) for e in lst["recordings"]], [(rid, "interrupted")])
        self.assertEqual(sorted(os.listdir(folder)), [rid + ".partial.mcap"])
        f = s2.get("/api/recordings/%s/recording.mcap" % rid)
        self.assertEqual(f.status, 200, f.describe())
        data = f.body
        self.assertEqual(data[:8], MAGIC)
        self.assertNotEqual(data[-8:], MAGIC, "no footer: cut short")
        recs = mcap_records(data)
        ops = [op for op, _, _ in recs]
        self.assertEqual(ops[:2], [0x01, 0x0C], "header, then the metadata")
        chunks = [c for op, _, c in recs if op == 0x06]
        self.assertGreaterEqual(len(chunks), 3)
        states = 0
        for c in chunks:
            inner = chunk_records(c)
            states += sum(1 for op, _, body in inner if op == 0x05 and b'"attitude_desired":{"euler_deg"' in body)
        self.assertGreater(states, 1000)
        # The restarted server records again.
        self.assertEqual(s2.post("/api/recording/start").status, 200)
        self.assertEqual(s2.post("/api/recording/stop").status, 200)


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_mcap_routes.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
