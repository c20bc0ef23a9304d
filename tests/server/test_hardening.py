#!/usr/bin/python3
"""End-to-end tests of the server's defences against hostile or careless input (issue 10).

Usage: /usr/bin/python3 tests/server/test_hardening.py PATH/TO/auvtune [unittest options]

Each defect the hostile-input probe found gets the test that would have caught it: deep JSON,
an expensive experiment body, runs without a bound, unauthenticated sockets, huge schedules,
connection slots, the token cookie, a full or read-only disk, and the header corner cases.
Standard library only; every server runs on its own temporary data directory.
"""

import json
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import (  # noqa: E402
    HandshakeRefused, WSClosed, binary_from_argv, hello_of, non_loopback_ipv4, raw_http)
import test_server  # noqa: E402
from test_server import ServerTestCase, figure, wait_for  # noqa: E402

DEEP = 100000  # levels: about 200 KB, well under the 1 MiB body limit


def deep_array(n=DEEP):
    return ("[" * n + "]" * n).encode()


def deep_object(n=DEEP):
    return ('{"a":' * n + "1" + "}" * n).encode()


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS for %d" % pid)


class DeepJsonTests(ServerTestCase):
    def test_deep_bodies_on_three_routes_are_refused_and_the_server_lives(self):
        before = self.config()
        for route, method in (("/api/sim/pause", "POST"), ("/api/experiments", "POST"),
                              ("/api/schedule", "PUT")):
            for name, body in (("array", deep_array()), ("object", deep_object())):
                with self.subTest(route=route, body=name):
                    r = self.s.request(method, route, raw_body=body)
                    e = self.assertErrorShape(r, 400, "malformed")
                    self.assertIn("deeper than 64 levels", e["message"])
                    self.s.health()
        self.assertTrue(self.s.alive())
        after = self.config()
        self.assertEqual(after["live"], before["live"])
        self.assertEqual(after["controllers"], before["controllers"])
        self.assertEqual(self.s.get("/api/experiments").json["experiments"], [])
        # 64 levels are the limit; 65 are not.
        ok = ("[" * 64 + "]" * 64).encode()
        r = self.s.post("/api/sim/pause", raw_body=ok)
        self.assertErrorShape(r, 400)  # a list is not a pause body, but it was read
        self.assertNotIn("deeper", r.json["error"]["message"])
        r = self.s.post("/api/sim/pause", raw_body=("[" * 65 + "]" * 65).encode())
        self.assertIn("deeper than 64", self.assertErrorShape(r, 400, "malformed")["message"])

    def test_deep_websocket_message(self):
        c = self.ws()
        hello_of(c)
        c.send_text("[" * 30000 + "]" * 30000)  # 60 KB, under the 64 KiB message limit
        m = c.recv_until(lambda m: m["type"] == "error")[0]
        self.assertEqual(m["error"]["code"], "malformed")
        self.assertIn("deeper than 64", m["error"]["message"])
        c.send_json({"type": "ping", "id": "after"})
        self.assertEqual(c.recv_until(lambda m: m["type"] == "ack")[0]["id"], "after")
        self.s.health()

    def test_deep_experiment_body_is_answered_without_formatting_it(self):
        # 50 KB of nesting inside a valid-looking request took 13 s and 1.9 GB when it was
        # pretty-printed before validation. The time is measured in bench/, not asserted here.
        body = b'{"scenario": "paper-table4", "overrides": {"controllers.pid.kp": ' + \
            b"[" * 25000 + b"]" * 25000 + b"}}"
        rss0 = rss_kb(self.s.proc.pid)
        r = self.s.post("/api/experiments", raw_body=body)
        self.assertErrorShape(r, 400, "malformed")
        self.assertLess(rss_kb(self.s.proc.pid) - rss0, 50 * 1024, "RSS grew by over 50 MB")
        # At 64 levels or fewer the body is read and refused by the schema, not formatted first.
        body = {"scenario": "paper-table4", "overrides": {"controllers.pid.kp": [[[[1]]]]}}
        e = self.assertErrorShape(self.s.post("/api/experiments", body), 422, "invalid")
        self.assertEqual(e["field"], "overrides.controllers.pid.kp")

    def test_duplicate_keys_are_refused(self):
        for route, method, text in (
                ("/api/setpoint", "PUT", b'{"theta_deg": 5, "theta_deg": 50}'),
                ("/api/experiments", "POST", b'{"scenario": "paper-table4", "scenario": "tank-bump"}'),
                ("/api/gains/pid", "PUT", b'{"kp": [1, 1, 1], "ki": [0, 0, 0], "kp": [9, 9, 9]}')):
            with self.subTest(route=route):
                before = self.config()["live"]
                e = self.assertErrorShape(self.s.request(method, route, raw_body=text), 400, "malformed")
                self.assertIn("appears twice", e["message"])
                self.assertEqual(self.config()["live"], before)
        c = self.ws()
        hello_of(c)
        c.send_text('{"type": "ping", "type": "set_setpoint", "theta_deg": 20}')
        m = c.recv_until(lambda m: m["type"] == "error")[0]
        self.assertIn("appears twice", m["error"]["message"])


class HeaderTests(ServerTestCase):
    def raw(self, text):
        return raw_http(self.s.host, self.s.port, text.encode("latin-1"))

    def test_second_host_header_refused(self):
        st, _, body = self.raw("GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: evil.example\r\n"
                               "Connection: close\r\n\r\n")
        self.assertEqual(st, 400, body)
        self.assertEqual(json.loads(body)["error"]["field"], "Host")
        self.assertIn("more than one Host", json.loads(body)["error"]["message"])

    def test_obs_fold_refused(self):
        for fold in ("\r\n continued", "\r\n\tcontinued"):
            with self.subTest(fold=repr(fold)):
                st, _, body = self.raw("GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Note: a" + fold +
                                       "\r\nConnection: close\r\n\r\n")
                self.assertEqual(st, 400, body)
                self.assertIn("folded", json.loads(body)["error"]["message"])
        self.s.health()


class LimitAndCancelTests(ServerTestCase):
    def setUp(self):
        self.s = self.start_server(args=["--max-steps", "2000000", "--max-rows", "20000", "--workers", "1"])

    def wait_status(self, eid, statuses, timeout=20):
        return wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] in statuses and
                        self.s.get("/api/experiments/" + eid).json, timeout, 0.05, "%s in %s" % (eid, statuses))

    def test_limits_refuse_with_the_field_and_create_nothing(self):
        cases = [
            ({"scenario.duration": 1e5}, None, "overrides.scenario.duration", "--max-steps"),
            ({"physics.dt": 1e-6, "controllers.rate_hz": 1000}, None, "overrides.physics.dt", "--max-steps"),
            ({"scenario.duration": 1000}, 1000, "timeseries_rate_hz", "--max-rows"),
        ]
        for overrides, rate, field, flag in cases:
            with self.subTest(overrides=overrides):
                body = {"scenario": "paper-table4", "overrides": overrides}
                if rate:
                    body["timeseries_rate_hz"] = rate
                e = self.assertErrorShape(self.s.post("/api/experiments", body), 422, "invalid", field)
                self.assertIn(flag, e["message"])
                self.assertIn("valid: at most", e["message"])
        self.assertEqual(self.s.get("/api/experiments").json["experiments"], [])
        self.assertEqual(os.listdir(os.path.join(self.s.data_dir, "experiments")), [])

    def test_cancel_running_and_queued_and_delete_running(self):
        c = self.ws()
        hello_of(c)
        long = {"scenario": "paper-table4", "overrides": {"scenario.duration": 1900}, "timeseries_rate_hz": 10}
        running = self.s.post("/api/experiments", long).json["id"]
        queued = self.s.post("/api/experiments", long).json["id"]
        self.wait_status(running, ("running",))
        r = self.s.post("/api/experiments/%s/cancel" % queued, {})
        self.assertEqual((r.status, r.json["status"]), (200, "cancelled"), r.describe())
        r = self.s.post("/api/experiments/%s/cancel" % running, {})
        self.assertEqual((r.status, r.json["status"]), (202, "cancelling"), r.describe())
        j = self.wait_status(running, ("cancelled",), 10)
        self.assertIsNone(j["metrics"])
        self.assertEqual(j["error"], "cancelled by a client")
        self.assertErrorShape(self.s.get("/api/experiments/%s/timeseries.csv" % running), 404)
        ev = c.recv_until(lambda m: m["type"] == "event" and m.get("event") == "experiment" and
                          m["id"] == running and m["status"] == "cancelled")[0]
        self.assertEqual(ev["status"], "cancelled")
        self.assertErrorShape(self.s.post("/api/experiments/%s/cancel" % running, {}), 409, "conflict")
        self.assertErrorShape(self.s.post("/api/experiments/e000000000000/cancel", {}), 404, "not_found")
        # DELETE of a running experiment cancels it and removes it.
        third = self.s.post("/api/experiments", long).json["id"]
        self.wait_status(third, ("running",))
        r = self.s.delete("/api/experiments/" + third)
        self.assertEqual(r.status, 200, r.describe())
        self.assertErrorShape(self.s.get("/api/experiments/" + third), 404)
        self.assertNotIn(third, os.listdir(os.path.join(self.s.data_dir, "experiments")))
        # The worker is free again: a short run completes.
        short = self.s.post("/api/experiments", {"scenario": "paper-table4"}).json["id"]
        self.assertEqual(self.wait_status(short, ("done",), 20)["status"], "done")

    def test_timeseries_streams_from_disk(self):
        eid = self.s.post("/api/experiments", {"scenario": "paper-table4", "timeseries_rate_hz": 100}).json["id"]
        self.wait_status(eid, ("done",))
        r = self.s.get("/api/experiments/%s/timeseries.csv" % eid)
        self.assertEqual(r.status, 200)
        self.assertEqual(r.header("Content-Type"), "text/csv; charset=utf-8")
        self.assertEqual(int(r.header("Content-Length")), len(r.body))
        path = os.path.join(self.s.data_dir, "experiments", eid, "timeseries.csv")
        with open(path, "rb") as f:
            self.assertEqual(f.read(), r.body)
        self.assertEqual(r.body.count(b"\n"), 5001)


class ReportMemoryTests(ServerTestCase):
    def test_long_run_report_has_bounded_memory_and_is_cached(self):
        # 2,000 s at a 10 ms step: 200,000 samples, which cost about 360 MB (1.8 KB a sample)
        # when the report kept every one.
        body = {"scenario": "paper-table4", "timeseries_rate_hz": 10,
                "overrides": {"scenario.duration": 2000, "physics.dt": 0.01, "controllers.rate_hz": 100}}
        eid = self.s.post("/api/experiments", body).json["id"]
        wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] == "done", 60, 0.1, "the run")
        rss0 = rss_kb(self.s.proc.pid)
        r = self.s.get("/api/experiments/%s/report" % eid, timeout=120)
        self.assertEqual(r.status, 200, r.describe())
        grown_mb = (rss_kb(self.s.proc.pid) - rss0) / 1024.0
        figure("report of a 200,000-sample run: RSS growth", "%.0f MB" % grown_mb)
        self.assertLess(grown_mb, 150, "the report kept too much of the run")
        self.assertIn(b"<img", r.body)
        # Rendered once and cached beside the experiment; the second answer is that file.
        path = os.path.join(self.s.data_dir, "experiments", eid, "report.html")
        with open(path, "rb") as f:
            self.assertEqual(f.read(), r.body)
        r2 = self.s.get("/api/experiments/%s/report" % eid)
        self.assertEqual((r2.status, r2.body), (200, r.body))
        self.assertEqual(r2.header("Content-Security-Policy"), r.header("Content-Security-Policy"))
        # Deleting the experiment deletes its report.
        self.assertEqual(self.s.delete("/api/experiments/" + eid).status, 200)
        self.assertErrorShape(self.s.get("/api/experiments/%s/report" % eid), 404, "not_found")


class StoredConfigTests(ServerTestCase):
    def test_report_of_a_config_this_engine_no_longer_reads_is_409(self):
        # Issue 11: a stored experiment whose config.json no longer parses answered 500.
        eid = self.s.post("/api/experiments", {"scenario": "paper-table4"}).json["id"]
        wait_for(lambda: self.s.get("/api/experiments/" + eid).json["status"] == "done", 20, 0.05, "the run")
        path = os.path.join(self.s.data_dir, "experiments", eid, "config.json")
        with open(path) as f:
            cfg = json.load(f)
        cfg["physics"]["dtt"] = cfg["physics"].pop("dt")  # as if an older engine had named it so
        with open(path, "w") as f:
            json.dump(cfg, f)
        e = self.assertErrorShape(self.s.get("/api/experiments/%s/report" % eid), 409, "conflict")
        self.assertIn("no longer reads", e["message"])
        self.assertTrue(e["field"].startswith("config.physics"), e)
        self.s.health()


class ScheduleCapTests(ServerTestCase):
    def setUp(self):
        self.s = self.start_server(args=["--max-schedule-rows", "1000"])

    def rows(self, n):
        return [{"t": 0.05 * i, "phi_deg": 0, "theta_deg": (i % 7) - 3, "psi_deg": 0} for i in range(n)]

    def test_cap_and_real_time_with_the_largest_schedule(self):
        before = self.config()["live"]
        e = self.assertErrorShape(self.s.put("/api/schedule", {"schedule": self.rows(1001)}), 422, "invalid",
                                  "schedule")
        self.assertIn("1 to 1000 rows", e["message"])
        self.assertIn("--max-schedule-rows", e["message"])
        self.assertEqual(self.config()["live"], before)
        self.assertOk(self.s.put("/api/schedule", {"schedule": self.rows(1000)}))
        self.assertEqual(len(self.config()["live"]["schedule"]), 1000)
        h0 = self.s.health()
        time.sleep(2.0)
        h1 = self.s.health()
        missed = h1["sim"]["missed_deadlines"] - h0["sim"]["missed_deadlines"]
        batches = h1["publish"]["batches"] - h0["publish"]["batches"]
        figure("1000-row schedule over 2 s", "%d missed deadlines, %d batches" % (missed, batches))


class ConnectionSlotTests(ServerTestCase):
    def setUp(self):
        self.s = self.start_server(args=["--max-connections-per-address", "8", "--request-timeout", "1"])

    def test_per_address_limit(self):
        socks = [socket.create_connection((self.s.host, self.s.port), timeout=5) for _ in range(8)]
        try:
            r = wait_for(lambda: (lambda r: r if r.status == 503 else None)(self.s.get("/api/health", timeout=3)),
                         5, 0.05, "a 503 for the 9th connection")
            e = self.assertErrorShape(r, 503, "busy")
            self.assertIn("from 127.0.0.1 (at most 8)", e["message"])
        finally:
            for s in socks:
                s.close()
        wait_for(lambda: self.s.get("/api/health").status == 200, 5, 0.05, "the server to serve again")

    def test_slow_header_is_cut_off(self):
        # Slowloris: a header that never ends holds its slot for --request-timeout, no longer.
        s = socket.create_connection((self.s.host, self.s.port), timeout=5)
        try:
            s.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            t0 = time.monotonic()
            closed = False
            while not closed and time.monotonic() - t0 < 4.0:
                if select.select([s], [], [], 0.1)[0]:
                    try:
                        self.assertFalse(s.recv(65536).startswith(b"HTTP/1.1 200"))
                    except OSError:
                        pass
                    closed = True
                else:
                    try:
                        s.sendall(b"X-Slow: 1\r\n")
                    except OSError:
                        closed = True
            waited = time.monotonic() - t0
            self.assertTrue(closed, "a trickling client was kept for over 4 s with --request-timeout 1")
            figure("slow header cut off after", "%.2f s (--request-timeout 1)" % waited)
        finally:
            s.close()
        self.s.health()


class TokenServerCase(ServerTestCase):
    args = []

    def setUp(self):
        addr = non_loopback_ipv4()
        if not addr:
            self.skipTest("this machine has no non-loopback IPv4 address to bind to")
        self.s = self.start_server(host=addr, args=self.args)


class UnauthenticatedSocketTests(TokenServerCase):
    args = ["--auth-timeout", "1"]

    def test_nothing_before_auth_then_closed(self):
        c = self.ws(token=False)
        # A token holder changes the gains: an event every authenticated client gets.
        g = self.config()["controllers"]["pid"]
        self.assertOk(self.s.put("/api/gains/pid", {"gains": {"kp": g["kp"]}}))
        t0 = time.monotonic()
        got = []
        try:
            while True:
                got.append(c.recv_json(5))
        except WSClosed as e:
            code = e.code
        waited = time.monotonic() - t0
        self.assertEqual(code, 1008)
        self.assertTrue(all(m["type"] == "error" and m["error"]["code"] == "unauthorized" for m in got), got)
        self.assertLess(waited, 4.0)

    def test_separate_budget(self):
        pending = [self.ws(token=False) for _ in range(16)]
        with self.assertRaises(HandshakeRefused) as cm:
            self.ws(token=False)
        self.assertEqual(cm.exception.status, 503)
        self.assertIn("waiting to authenticate", cm.exception.json["error"]["message"])
        # The token holder is not locked out, over REST or WebSocket.
        self.s.health()
        c = self.ws(token=True)
        self.assertEqual(hello_of(c)["protocol"], 1)
        # One of the waiting sockets authenticates: it leaves the budget and gets its hello.
        pending[0].send_json({"type": "auth", "token": self.s.token})
        self.assertEqual(hello_of(pending[0])["protocol"], 1)
        for p in pending[1:]:
            p.close_socket()
        wait_for(lambda: self._try_unauth(), 5, 0.1, "the budget to free up")

    def _try_unauth(self):
        try:
            self.ws(token=False)
            return True
        except HandshakeRefused:
            return False


class ReservedSlotTests(TokenServerCase):
    args = ["--max-connections", "24", "--max-connections-per-address", "24"]

    def test_last_slots_are_for_token_holders(self):
        socks = [socket.create_connection((self.s.host, self.s.port), timeout=5) for _ in range(8)]
        try:
            time.sleep(0.2)
            e = self.assertErrorShape(self.s.get("/api/health", token=False), 503, "busy")
            self.assertIn("too many connections", e["message"])
            self.s.health()  # with the token
        finally:
            for s in socks:
                s.close()


class CookieTests(TokenServerCase):
    def test_token_query_sets_cookie_and_redirects(self):
        r = self.s.get("/?token=" + self.s.token, token=False)
        self.assertEqual(r.status, 302, r.describe())
        self.assertEqual(r.header("Location"), "/")
        cookie = r.header("Set-Cookie")
        self.assertEqual(cookie, "auvtune_token=%s; Path=/; HttpOnly; SameSite=Strict" % self.s.token)
        r = self.s.get("/index.html?view=x&token=" + self.s.token, token=False)
        self.assertEqual(r.header("Location"), "/index.html?view=x")
        jar = {"Cookie": "auvtune_token=" + self.s.token}
        r = self.s.get("/", token=False, headers=jar)
        self.assertEqual(r.status, 200, r.describe())
        self.assertTrue(r.header("Content-Type").startswith("text/html"))
        self.assertEqual(self.s.get("/api/health", token=False, headers=jar).status, 200)
        self.assertOk(self.s.put("/api/setpoint", {"theta_deg": 7}, token=False, headers=jar))
        c = self.ws(token=False, headers=jar)
        self.assertEqual(hello_of(c)["protocol"], 1)
        # Wrong ones: refused, and nothing set.
        r = self.s.get("/?token=" + "0" * 48, token=False)
        self.assertErrorShape(r, 401, "unauthorized")
        self.assertIsNone(r.header("Set-Cookie"))
        bad = {"Cookie": "other=1; auvtune_token=" + "0" * 48}
        self.assertErrorShape(self.s.get("/api/health", token=False, headers=bad), 401)
        self.assertErrorShape(self.s.get("/", token=False), 401)


class DiskTests(ServerTestCase):
    """A tmpfs of 6 MB as the data folder: filled, then made read-only. (Two paper runs at
    100 Hz must fit: each is a 1 MB CSV and a 1.3 MB run.mcap.)"""

    def setUp(self):
        if os.geteuid() != 0:
            self.skipTest("mounting a tmpfs needs root")
        self.mnt = tempfile.mkdtemp(prefix="auvtune-tmpfs-")
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=6m", "tmpfs", self.mnt],
                           capture_output=True, text=True)
        if r.returncode != 0:
            self.skipTest("cannot mount a tmpfs here: " + r.stderr.strip())
        self.addCleanup(lambda: (subprocess.run(["umount", "-l", self.mnt]), os.rmdir(self.mnt)))
        self.s = self.start_server(data_dir=self.mnt, args=["--workers", "1"])

    def test_full_then_read_only(self):
        before = self.config()["live"]
        body = {"scenario": "paper-table4", "timeseries_rate_hz": 100}
        r = self.s.post("/api/experiments", body)
        self.assertEqual(r.status, 202, r.describe())
        first = r.json["id"]
        wait_for(lambda: self.s.get("/api/experiments/" + first).json["status"] == "done", 20, 0.05, "the run")
        # Something else fills the disk.
        filler = os.path.join(self.mnt, "filler")
        with open(filler, "wb") as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
                    f.flush()
            except OSError:
                pass
        for _ in range(3):
            e = self.assertErrorShape(self.s.post("/api/experiments", body), 507, "disk_full")
            self.assertIn("disk is full", e["message"])
        self.assertEqual([x["id"] for x in self.s.get("/api/experiments").json["experiments"]], [first])
        # What was written stays readable, and nothing half-made is left behind.
        self.assertEqual(self.s.get("/api/experiments/%s/timeseries.csv" % first).status, 200)
        self.assertEqual(os.listdir(os.path.join(self.mnt, "experiments")), [first])
        os.remove(filler)
        r = self.s.post("/api/experiments", body)
        self.assertEqual(r.status, 202, r.describe())
        second = r.json["id"]
        wait_for(lambda: self.s.get("/api/experiments/" + second).json["status"] == "done", 20, 0.05, "the run")
        subprocess.run(["mount", "-o", "remount,ro", self.mnt], check=True)
        e = self.assertErrorShape(self.s.post("/api/experiments", body), 503, "read_only")
        self.assertIn("read-only", e["message"])
        self.assertEqual(self.s.get("/api/experiments/%s/timeseries.csv" % second).status, 200)
        self.assertEqual(self.config()["live"], before)
        self.s.health()
        subprocess.run(["mount", "-o", "remount,rw", self.mnt], check=True)

if __name__ == "__main__":
    test_server.BIN, args = binary_from_argv(sys.argv, "test_hardening.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    sys.exit(0 if prog.result.wasSuccessful() else 1)
