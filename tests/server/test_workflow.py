#!/usr/bin/python3
"""End-to-end tests of the server's part of the tuning workflow (issue 16): gain presets over
REST (PROTOCOL.md "Presets") and the live scenario's defined end (hold, pause, loop).

Usage: /usr/bin/python3 tests/server/test_workflow.py PATH/TO/auvtune [unittest options]

Standard library only; each test starts its own server on a fresh data directory.
"""

import os
import socket
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import binary_from_argv, hello_of, ServerProc  # noqa: E402

BIN = None


class ServerCase(unittest.TestCase):
    maxDiff = 4000

    def start_server(self, **kw):
        s = ServerProc(BIN, **kw)
        s.start()
        self.addCleanup(self._stop, s)
        return s

    def _stop(self, s):
        s.stop()
        if not os.environ.get("AUVTUNE_KEEP_DATA"):
            s.remove_dirs()

    def start_with_ws(self):
        s = self.start_server()
        ws = s.ws()
        self.addCleanup(ws.close_socket)
        hello_of(ws)
        return s, ws

    def assertError(self, r, status, code, field):
        self.assertEqual(r.status, status, r.describe())
        e = r.json["error"]
        self.assertEqual((e["code"], e["field"]), (code, field), e)
        self.assertTrue(e["message"])
        return e



class PresetTests(ServerCase):
    def test_save_list_get_apply_delete_and_survive_a_restart(self):
        s = self.start_server()
        ws = s.ws()
        self.addCleanup(ws.close_socket)
        hello_of(ws)
        r = s.put("/api/presets/fast-pid", {"controller": "pid", "gains": {"kp": [80, 80, 80], "kd": [20, 20, 20]}})
        self.assertEqual(r.status, 201, r.describe())
        saved = r.json
        # Stored resolved: the keys not given are the paper's defaults.
        self.assertEqual(saved["gains"]["kp"], [80, 80, 80])
        self.assertEqual(saved["gains"]["ki"], [10, 10, 5])
        # Every client hears of it.
        deadline = time.monotonic() + 5
        seen = None
        while time.monotonic() < deadline and seen is None:
            m = ws.recv_json(timeout=5)
            if m.get("type") == "event" and m.get("event") == "preset":
                seen = m
        self.assertEqual((seen["name"], seen["action"]), ("fast-pid", "created"))
        r = s.put("/api/presets/fast-pid", {"controller": "pid", "gains": {"kp": [90, 90, 90]}})
        self.assertEqual(r.status, 200, r.describe())
        s.put("/api/presets/calm-adaptive", {"controller": "adaptive", "gains": {"kd": [10, 5, 5]}})
        names = [p["name"] for p in s.get("/api/presets").json["presets"]]
        self.assertEqual(names, ["calm-adaptive", "fast-pid"])
        self.assertEqual(s.get("/api/presets/fast-pid").json["gains"]["kp"], [90, 90, 90])
        # Applied as any gain change: the live config then runs it.
        preset = s.get("/api/presets/fast-pid").json
        r = s.put("/api/gains/pid", {"gains": preset["gains"]})
        self.assertEqual(r.status, 200, r.describe())
        self.assertEqual(s.get("/api/config").json["controllers"]["pid"]["kp"], [90, 90, 90])
        # A restart keeps them (they are files in the data folder).
        data = s.data_dir
        s.stop()
        s2 = self.start_server(data_dir=data)
        self.assertEqual([p["name"] for p in s2.get("/api/presets").json["presets"]], names)
        r = s2.delete("/api/presets/fast-pid")
        self.assertEqual(r.status, 200, r.describe())
        self.assertError(s2.get("/api/presets/fast-pid"), 404, "not_found", "name")
        self.assertError(s2.delete("/api/presets/fast-pid"), 404, "not_found", "name")

    def test_bad_presets_are_refused_naming_the_field_and_change_nothing(self):
        s = self.start_server()
        s.put("/api/presets/keep", {"controller": "pid", "gains": {"kp": [70, 70, 70]}})
        before = s.get("/api/presets").json
        bad = [
            ("keep", {"controller": "lqr", "gains": {}}, "controller"),
            ("keep", {"controller": "pid"}, "gains"),
            ("keep", {"controller": "pid", "gains": {"kp": [1, 2]}}, "gains.kp"),
            ("keep", {"controller": "pid", "gains": {"kp": [float("nan")] * 3}}, None),
            ("keep", {"controller": "pid", "gains": {"kpp": [1, 2, 3]}}, "gains.kpp"),
            ("keep", {"controller": "pid", "gains": {}, "colour": "red"}, "colour"),
            (".hidden", {"controller": "pid", "gains": {}}, "name"),
            ("a" * 65, {"controller": "pid", "gains": {}}, "name"),
        ]
        for name, body, field in bad:
            r = s.put("/api/presets/" + name, body)
            self.assertIn(r.status, (400, 422), (name, body, r.describe()))
            if field is not None and r.status == 422:
                self.assertEqual(r.json["error"]["field"], field, (body, r.json))
        self.assertEqual(s.get("/api/presets").json, before)
        self.assertEqual(s.get("/api/presets/keep").json["gains"]["kp"], [70, 70, 70])


class ScenarioEndTests(ServerCase):
    """paper-table4 at full speed past its 50 s: the end event, then what scenario.end says."""

    def run_past_the_end(self, s, ws, end=None):
        body = {"end": end} if end else {}
        self.assertEqual(s.post("/api/sim/reset", body).status, 200)
        self.assertEqual(s.post("/api/sim/resume", {}).status, 200)  # a reset keeps a pause
        self.assertEqual(s.put("/api/sim/speed", {"speed": "max"}).status, 200)
        events = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            m = ws.recv_json(timeout=10)
            if m.get("type") == "event":
                events.append(m)
                if m["event"] == "end":
                    break
        kinds = [e["event"] for e in events]
        self.assertIn("end", kinds, kinds)
        return events, events[-1]

    def test_hold_stops_the_vehicle_before_any_wall(self):
        s, ws = self.start_with_ws()
        events, end = self.run_past_the_end(s, ws)
        self.assertEqual(end["end"], "hold")
        self.assertAlmostEqual(end["t"], 50.0, places=6)
        self.assertEqual(end["setpoint"]["u"], 0.0)
        # Table 4's last row is held: theta 20 deg.
        self.assertEqual(end["setpoint"]["theta_deg"], 20.0)
        # 40 s more: the vehicle stops and never touches a wall.
        deadline = time.monotonic() + 60
        while s.get("/api/health").json["sim"]["t"] < 90 and time.monotonic() < deadline:
            m = ws.recv_json(timeout=10)
            if m.get("type") == "event":
                events.append(m)
        st = s.get("/api/state").json
        self.assertGreater(st["status"]["t"], 90)
        self.assertNotIn("contact_begin", [e["event"] for e in events])
        self.assertLess(abs(st["sample"]["u"]), 1e-3, st)
        self.assertEqual(s.get("/api/config").json["live"]["schedule"][0]["u"], 0.0)

    def test_pause_and_loop(self):
        s, ws = self.start_with_ws()
        _, end = self.run_past_the_end(s, ws, "pause")
        self.assertEqual(end["end"], "pause")
        time.sleep(0.3)
        h = s.get("/api/health").json["sim"]
        self.assertFalse(h["running"])
        self.assertAlmostEqual(h["t"], 50.0, places=2)
        _, end = self.run_past_the_end(s, ws, "loop")
        self.assertEqual(end["end"], "loop")
        # The next event is the loop's reset, by the schedule, back at t = 0.
        m = ws.recv_json(timeout=10)
        while m.get("type") != "event":
            m = ws.recv_json(timeout=10)
        self.assertEqual((m["event"], m["by"], m["scenario"]), ("reset", "schedule", "paper-table4"))
        self.assertLess(s.get("/api/health").json["sim"]["t"], 50.0)

    def test_a_bad_end_is_refused_and_changes_nothing(self):
        s, _ = self.start_with_ws()
        s.post("/api/sim/pause", {})
        t0 = s.get("/api/health").json["sim"]["t"]
        r = s.post("/api/sim/reset", {"end": "explode"})
        self.assertError(r, 422, "invalid", "end")
        self.assertEqual(s.get("/api/health").json["sim"]["t"], t0)


class FinishedSegmentsTests(ServerCase):
    """A page loaded (or reloaded) mid-run gets the segments that closed before it in hello, the
    same list a page that ran along derives from the state batches (a segment's metrics are final
    when a batch carries another segment's), and a reset empties it."""

    def test_hello_lists_the_segments_a_page_that_ran_along_has(self):
        s, ws = self.start_with_ws()
        self.assertEqual(s.post("/api/sim/resume", {}).status, 200)
        # 10x: each 5 s segment spans many batches (at "max" one batch holds several segments,
        # and the page, like this list, sees only the last metrics of each batch).
        self.assertEqual(s.put("/api/sim/speed", {"speed": 10}).status, 200)
        derived, last = [], None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(derived) < 4:
            m = ws.recv_json(timeout=10)
            if m.get("type") != "state" or "metrics" not in m:
                continue
            if last is not None and m["metrics"]["index"] != last["index"]:
                derived.append(last)
            last = m["metrics"]
        self.assertGreaterEqual(len(derived), 4, "four segments closed")
        self.assertEqual(s.post("/api/sim/pause", {}).status, 200)
        # Read the stream dry, so that the list below is complete up to the pause.
        try:
            while True:
                m = ws.recv_json(timeout=1.0)
                if m.get("type") == "state" and "metrics" in m:
                    if m["metrics"]["index"] != last["index"]:
                        derived.append(last)
                    last = m["metrics"]
        except socket.timeout:
            pass  # a second with nothing new: the pause has taken
        late = s.ws()
        self.addCleanup(late.close_socket)
        h = hello_of(late)
        self.assertEqual(h["finished_segments"], derived[-12:])
        self.assertEqual([m["index"] for m in h["finished_segments"]][:4], [0, 1, 2, 3])
        self.assertEqual(h["state"]["metrics"]["index"], last["index"], "the running one is not listed")
        # A reset starts a new run with an empty list.
        self.assertEqual(s.post("/api/sim/reset", {}).status, 200)
        again = s.ws()
        self.addCleanup(again.close_socket)
        self.assertEqual(hello_of(again)["finished_segments"], [])


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_workflow.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
