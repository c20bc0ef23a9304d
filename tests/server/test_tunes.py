#!/usr/bin/python3
"""End-to-end tests of tunes over REST (issue 13, "Server and dashboard"; PROTOCOL.md "Tunes").

Usage: /usr/bin/python3 tests/server/test_tunes.py PATH/TO/auvtune [unittest options]
   or: AUVTUNE_BIN=PATH/TO/auvtune /usr/bin/python3 tests/server/test_tunes.py

Standard library only. Each test starts its own server(s) on a fresh data directory. The tunes
are real (NLopt on the paper scenario), kept small with a short `set` of scenario.duration and
a budget of about 20; seeds are fixed, so the results are the same on every machine.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import binary_from_argv, hello_of, ServerProc, http_request, wait_for  # noqa: E402

BIN = None


# paper-table4's first two rows (a schedule may not outlast the scenario).
FIRST_STEPS = [{"t": 0, "u": 0.4, "phi_deg": 0, "theta_deg": 0, "psi_deg": 0},
               {"t": 5, "u": 0.4, "phi_deg": 0, "theta_deg": -20, "psi_deg": 20}]


def tune_spec(budget=20, duration_s=10, seed=3):
    """PID k_p and k_d (one value for the three axes, log scale) on the first step(s) of
    paper-table4: mean 2 % settling, not settled = 5 s."""
    s = {"scenario.duration": duration_s}
    if duration_s < 50:
        s["scenario.schedule"] = FIRST_STEPS
    return {"name": "e2e-pid", "controller": "pid",
            "set": s,
            "parameters": [
                {"path": "controllers.pid.kp", "min": 10, "max": 2000, "log": True, "per_axis": False},
                {"path": "controllers.pid.kd", "min": 5, "max": 500, "log": True, "per_axis": False}],
            "scenarios": ["paper-table4"],
            "objective": [{"metric": "steps.settling_2pct_s", "reduce": "mean", "penalty": 5.0}],
            "optimizer": {"budget": budget, "seed": seed}}


def eval_keys(folder):
    """(task, eval, x, objective) of every evaluation in a tune folder, in file order."""
    out = []
    with open(os.path.join(folder, "evaluations.jsonl")) as f:
        for line in f:
            if not line.endswith("\n"):
                continue  # torn by a kill -9: not an evaluation (the tuner drops it too)
            j = json.loads(line)
            out.append((j["task"], j["eval"], tuple(j["x"]), j["objective"]))
    return out


def cli_tune(spec, out_dir):
    """`auvtune tune SPEC --out out_dir`: its best.json."""
    d = tempfile.mkdtemp(prefix="auvtune-e2e-cli-tune-")
    try:
        path = os.path.join(d, "spec.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        p = subprocess.run([BIN, "tune", path, "--out", out_dir, "--jobs", "2"],
                           capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            raise AssertionError("auvtune tune exited %d: %s" % (p.returncode, p.stderr[-2000:]))
        with open(os.path.join(out_dir, "best.json")) as f:
            return json.load(f), p.stdout
    finally:
        shutil.rmtree(d, ignore_errors=True)


def thread_nice_values(pid):
    """{thread id: nice} of a process's worker threads, from /proc (field 19 of stat).

    The live simulation's thread ("auvtune-live") is left out: it runs at nice -10 on
    purpose and may start after a first sample, so it would read as a new thread."""
    out = {}
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            with open("/proc/%d/task/%s/comm" % (pid, tid)) as f:
                if f.read().strip() == "auvtune-live":
                    continue
            with open("/proc/%d/task/%s/stat" % (pid, tid)) as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue  # the thread ended meanwhile
        out[int(tid)] = int(fields[16])
    return out


class TuneTestCase(unittest.TestCase):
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

    def ws(self, s):
        c = s.ws()
        self.addCleanup(c.close_socket)
        return c

    def get_tune(self, s, tid):
        r = s.get("/api/tunes/" + tid)
        self.assertEqual(r.status, 200, r.describe())
        return r.json

    def wait_status(self, s, tid, statuses, timeout=120):
        return wait_for(lambda: (lambda j: j if j["status"] in statuses else None)(self.get_tune(s, tid)),
                        timeout, 0.05, "tune %s to be %s" % (tid, "/".join(statuses)))

    def assertError(self, r, status, code, field):
        self.assertEqual(r.status, status, r.describe())
        e = r.json["error"]
        self.assertEqual((e["code"], e["field"]), (code, field), e)
        self.assertTrue(e["message"])
        return e


class TuneApiTests(TuneTestCase):
    def test_openapi_lists_the_tune_routes(self):
        s = self.start_server()
        paths = s.get("/api/openapi.json").json["paths"]
        for method, path in (("post", "/api/tunes"), ("get", "/api/tunes"), ("get", "/api/tunes/{id}"),
                             ("post", "/api/tunes/{id}/cancel")):
            self.assertIn(method, paths.get(path, {}), "%s %s missing" % (method, path))

    def test_small_tune_progress_events_best_and_convergence(self):
        s = self.start_server(args=["--workers", "2"])
        c = self.ws(s)
        self.assertIn("tunes", hello_of(c)["capabilities"])
        spec = tune_spec(budget=20)
        r = s.post("/api/tunes", {"spec": spec})
        self.assertEqual(r.status, 202, r.describe())
        tid = r.json["id"]
        self.assertRegex(tid, r"^t[0-9a-f]{12}$")
        self.assertEqual((r.json["status"], r.json["budget"]), ("queued", 20))
        last, seen = c.recv_until(lambda m: m.get("event") == "tune" and m["id"] == tid
                                  and m["status"] in ("done", "failed", "cancelled"), timeout=120)
        events = [m for m in seen + [last] if m.get("event") == "tune" and m["id"] == tid]
        statuses = [m["status"] for m in events]
        self.assertEqual(statuses[0], "queued", statuses)
        self.assertIn("running", statuses)
        self.assertEqual(statuses[-1], "done", statuses)
        dones = [m["done"] for m in events]
        self.assertEqual(dones, sorted(dones), "progress went backwards")
        self.assertTrue(all(m["total"] == 20 for m in events), events)
        n = events[-1]["done"]
        self.assertTrue(10 <= n <= 20, n)  # the local polish may converge before the budget
        bests = [m["best"] for m in events if m["best"] is not None]
        self.assertTrue(bests, "no event carried a best objective")
        self.assertEqual(bests, sorted(bests, reverse=True), "the best so far got worse")

        j = self.get_tune(s, tid)
        self.assertEqual(j["status"], "done", j.get("error"))
        self.assertEqual(j["spec"], spec)
        self.assertEqual((j["progress"]["done"], j["budget"]), (n, 20))
        best = j["best"]
        self.assertEqual(best["objective"], events[-1]["best"])
        self.assertEqual(set(best["parameters"]), {"controllers.pid.kp", "controllers.pid.kd"})
        self.assertIn("controller=\"pid\"", best["set"])
        self.assertTrue(any(x.startswith("controllers.pid.kp=") for x in best["set"]), best["set"])
        self.assertLessEqual(best["objective"], j["start"]["objective"], "worse than the start")
        conv = j["convergence"]
        self.assertEqual(conv["n"], list(range(1, n + 1)))
        self.assertEqual(len(conv["objective"]), n)
        self.assertEqual(conv["best_so_far"][-1], best["objective"])
        finite = [b for b in conv["best_so_far"] if b is not None]
        self.assertEqual(finite, sorted(finite, reverse=True))
        self.assertIsNone(j["pareto"])
        # best.json in the folder is what GET shows.
        folder = os.path.join(s.data_dir, "tunes", tid)
        with open(os.path.join(folder, "best.json")) as f:
            self.assertEqual(json.load(f)["objective"], best["objective"])
        lst = s.get("/api/tunes").json["tunes"]
        self.assertEqual([(x["id"], x["status"], x["done"], x["best"]) for x in lst],
                         [(tid, "done", n, best["objective"])])
        # An ordinary tune folder: `auvtune tune` resumes it and runs nothing again.
        cli_best, out = cli_tune(spec, folder)
        self.assertIn("(%d reused" % n, out)
        self.assertEqual(cli_best["objective"], best["objective"])
        self.assertEqual(cli_best["parameters"], best["parameters"])
        for path in ("/api/tunes/nope", "/api/tunes/t000000000000", "/api/tunes/..%2f..%2ftoken"):
            self.assertError(s.get(path), 404, "not_found", "id")
        self.assertError(s.post("/api/tunes/%s/cancel" % tid), 409, "conflict", "id")

    def test_experiment_report_with_a_tune_section(self):
        s = self.start_server(args=["--workers", "2"])
        tid = s.post("/api/tunes", {"spec": tune_spec(budget=12)}).json["id"]
        body = {"scenario": "paper-table4", "overrides": {"scenario.duration": 10,
                                                          "scenario.schedule": FIRST_STEPS}}
        eid = s.post("/api/experiments", body).json["id"]
        # A tune not finished yet is refused naming the field, as is an unknown one.
        early = s.get("/api/experiments/%s/report?tune=%s" % (eid, tid))
        if early.status != 200:
            self.assertError(early, 409, "conflict", "tune")
        self.assertError(s.get("/api/experiments/%s/report?tune=t000000000000" % eid), 404, "not_found", "tune")
        self.wait_status(s, tid, ("done",))
        wait_for(lambda: s.get("/api/experiments/" + eid).json["status"] == "done", 60, 0.1, "the run")
        best = self.get_tune(s, tid)["best"]
        r = s.get("/api/experiments/%s/report?tune=%s" % (eid, tid), timeout=120)
        self.assertEqual(r.status, 200, r.describe())
        html = r.body.decode()
        self.assertIn("e2e-pid", html)                        # the tune's section, by its name
        self.assertIn("data:image/png;base64", html)          # its figures inline
        self.assertIn("%.6g" % best["objective"], html)       # the best objective in its table
        # The plain report stays as it was (and is the one cached).
        plain = s.get("/api/experiments/%s/report" % eid, timeout=120)
        self.assertEqual(plain.status, 200, plain.describe())
        self.assertNotIn("e2e-pid", plain.body.decode())

    def test_cancel_a_running_tune_at_lower_priority(self):
        s = self.start_server(args=["--workers", "2"])
        before = thread_nice_values(s.proc.pid)
        long_spec = tune_spec(budget=5000, duration_s=50)
        a = s.post("/api/tunes", {"spec": long_spec}).json["id"]
        b = s.post("/api/tunes", {"spec": tune_spec(budget=20)}).json["id"]
        wait_for(lambda: self.get_tune(s, a)["progress"]["done"] >= 3, 120, 0.05, "3 evaluations")
        # The tune's threads (its pool and its task) run at nice +10; none is added at nice 0.
        during = thread_nice_values(s.proc.pid)
        new = {t: n for t, n in during.items() if t not in before}
        self.assertGreaterEqual(len(new), 3, (before, during))
        self.assertTrue(all(n >= 10 for n in new.values()), new)
        r = s.post("/api/tunes/%s/cancel" % b)  # queued behind a
        self.assertEqual((r.status, r.json["status"]), (200, "cancelled"), r.describe())
        r = s.post("/api/tunes/%s/cancel" % a)
        self.assertEqual((r.status, r.json["status"]), (202, "cancelling"), r.describe())
        j = self.wait_status(s, a, ("cancelled",), 60)
        self.assertLess(j["progress"]["done"], 5000)
        self.assertGreaterEqual(len(j["convergence"]["n"]), 3, "evaluations kept")
        self.assertError(s.post("/api/tunes/%s/cancel" % a), 409, "conflict", "id")
        self.assertError(s.post("/api/tunes/nope/cancel"), 404, "not_found", "id")
        self.assertEqual(self.get_tune(s, b)["status"], "cancelled")
        # Not resumed by a restart; new tunes run after a cancel.
        s.stop()
        s2 = self.start_server(data_dir=s.data_dir, args=["--workers", "2"])
        self.assertEqual({x["id"]: x["status"] for x in s2.get("/api/tunes").json["tunes"]},
                         {a: "cancelled", b: "cancelled"})
        c = s2.post("/api/tunes", {"spec": tune_spec(budget=8)}).json["id"]
        self.assertEqual(self.wait_status(s2, c, ("done", "failed"))["status"], "done")
        self.assertEqual(s2.get("/api/tunes/" + a).json["status"], "cancelled")

    def test_bad_specs_refused_naming_the_field_and_nothing_created(self):
        s = self.start_server()
        good = tune_spec(budget=8)

        def with_(**kw):
            sp = json.loads(json.dumps(good))
            sp.update(kw)
            return {"spec": sp}

        def param(**kw):
            p = {"path": "controllers.pid.kp", "min": 10, "max": 2000}
            p.update(kw)
            return with_(parameters=[p])

        cases = [
            (param(path="controllers.pid.kq"), "spec.parameters[0].path"),
            (param(min="ten"), "spec.parameters[0].min"),
            (param(max=None), "spec.parameters[0].max"),
            (param(min=3000), "spec.parameters[0]"),
            (param(min=-1, log=True), "spec.parameters[0].log"),
            (param(step=1), "spec.parameters[0].step"),
            (with_(scenarios=["../../etc/passwd"]), "spec.scenarios[0]"),
            (with_(scenarios=[{"name": "/etc/passwd.json"}]), "spec.scenarios[0].name"),
            (with_(scenarios=["nope"]), "spec.scenarios[0]"),
            (with_(scenarios=[]), "spec.scenarios"),
            (with_(controller="lqr"), "spec.controller"),
            (with_(objective=[{"metric": "run.nope"}]), "spec.objective[0].metric"),
            (with_(optimizer={"budget": 0}), "spec.optimizer.budget"),
            (with_(optimizer={"budget": 10 ** 12}), "spec.optimizer.budget"),
            (with_(optimizer={"global": "GN_NOPE"}), "spec.optimizer.global"),
            (with_(optimizer={"seed": -1}), "spec.optimizer.seed"),
            (with_(budget=20), "spec.budget"),
            ({"spec": good, "force": True}, "force"),
            ({"spec": [1]}, "spec"),
            ({}, "spec"),
        ]
        for body, field in cases:
            with self.subTest(field=field, body=json.dumps(body)[:160]):
                r = s.post("/api/tunes", body)
                self.assertError(r, 422, "invalid", field)
        e = self.assertError(s.post("/api/tunes", with_(scenarios=["nope"])), 422, "invalid", "spec.scenarios[0]")
        self.assertIn("paper-table4", e["message"], "the valid names are listed")
        e = self.assertError(s.post("/api/tunes", param(min=3000)), 422, "invalid", "spec.parameters[0]")
        self.assertIn("3000", e["message"])
        # Not an object, not JSON, a non-finite number, too deep: 400 malformed.
        self.assertError(s.post("/api/tunes", [1]), 400, "malformed", None)
        raw = json.dumps({"spec": good}).replace('"min": 10', '"min": 1e400').encode()
        r = s.request("POST", "/api/tunes", raw_body=raw)
        self.assertIn(r.status, (400, 422), r.describe())
        r = s.request("POST", "/api/tunes", raw_body=b"[" * 100 + b"]" * 100)
        self.assertEqual(r.status, 400, r.describe())
        r = s.request("POST", "/api/tunes", raw_body=b'{"spec": ')
        self.assertEqual(r.status, 400, r.describe())
        self.assertEqual(s.get("/api/tunes").json["tunes"], [])
        self.assertEqual(os.listdir(os.path.join(s.data_dir, "tunes")), [])
        # The server is fine and takes a good one.
        r = s.post("/api/tunes", {"spec": good})
        self.assertEqual(r.status, 202, r.describe())
        self.assertEqual(self.wait_status(s, r.json["id"], ("done", "failed"))["status"], "done")

    def test_token_guards_the_tune_routes(self):
        from auvtune_testlib import non_loopback_ipv4
        host = non_loopback_ipv4()
        if not host:
            self.skipTest("no non-loopback IPv4 address")
        s = self.start_server(host=host)
        self.assertTrue(s.token)
        r = http_request(s.host, s.port, "POST", "/api/tunes", {"spec": tune_spec()})
        self.assertEqual(r.status, 401, r.describe())
        r = http_request(s.host, s.port, "GET", "/api/tunes")
        self.assertEqual(r.status, 401, r.describe())
        self.assertEqual(os.listdir(os.path.join(s.data_dir, "tunes")), [])

    def test_restart_resumes_a_tune_to_the_same_result(self):
        s = self.start_server(args=["--workers", "2"])
        # A budget the tune needs seconds for (a 50 s run takes about 25 ms): killed after 4
        # evaluations, it must still be running when the kill lands.
        budget = 160
        spec = tune_spec(budget=budget, duration_s=50, seed=5)
        tid = s.post("/api/tunes", {"spec": spec}).json["id"]
        at = wait_for(lambda: (lambda j: j if j["progress"]["done"] >= 4 else None)(self.get_tune(s, tid)),
                      120, 0.02, "4 evaluations")
        s.kill9()
        self.assertLess(at["progress"]["done"], budget, "the kill came too late")
        folder = os.path.join(s.data_dir, "tunes", tid)
        kept = len(eval_keys(folder))
        self.assertLess(kept, budget, "the tune had ended before the kill")
        s2 = self.start_server(data_dir=s.data_dir, args=["--workers", "2"])
        j = self.wait_status(s2, tid, ("done", "failed", "cancelled"))
        self.assertEqual(j["status"], "done", j.get("error"))
        self.assertEqual(j["progress"]["done"], len(eval_keys(folder)))
        self.assertGreaterEqual(j["progress"]["reused"], kept, "the evaluations on disk were redone")
        # The result of one uninterrupted `auvtune tune` of the same spec.
        fresh = tempfile.mkdtemp(prefix="auvtune-e2e-tune-fresh-")
        self.addCleanup(shutil.rmtree, fresh, True)
        cli_best, _ = cli_tune(spec, os.path.join(fresh, "out"))
        self.assertEqual(j["best"]["objective"], cli_best["objective"])
        self.assertEqual(j["best"]["parameters"], cli_best["parameters"])
        self.assertEqual(sorted(eval_keys(folder)), sorted(eval_keys(os.path.join(fresh, "out"))))
        self.assertEqual(cli_best["evaluations"], j["progress"]["done"])


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_tunes.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
