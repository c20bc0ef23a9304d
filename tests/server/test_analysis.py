#!/usr/bin/python3
"""End-to-end tests of GET /api/analysis (issue 14, "Where it shows"; PROTOCOL.md "Analysis").

Usage: /usr/bin/python3 tests/server/test_analysis.py PATH/TO/auvtune [unittest options]
   or: AUVTUNE_BIN=PATH/TO/auvtune /usr/bin/python3 tests/server/test_analysis.py

Standard library only (the cubic's roots by Durand-Kerner, no numpy). Each test starts its own
server on a fresh data directory; the live simulation starts paper-table4, whose PID gains and
vehicle give the closed-form check below.
"""

import functools
import json
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auvtune_testlib import binary_from_argv, ServerProc, wait_for  # noqa: E402

BIN = None
CONFIG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "config")

AXES = ("roll", "pitch", "yaw")
# paper-table4's PID gains and config/vehicle.json's inertia and linear damping.
KP, KD, KI = [60, 60, 45], [35, 35, 25], [10, 10, 5]
INERTIA = [0.2568, 0.3841, 0.3716]
DAMPING = [0.291, 0.373, 0.125]


def poly_roots(coeffs, iterations=500):
    """The roots of the polynomial coeffs[0] x^n + ... + coeffs[n] (Durand-Kerner)."""
    n = len(coeffs) - 1
    c = [x / coeffs[0] for x in coeffs]

    def p(z):
        return sum(ci * z ** (n - i) for i, ci in enumerate(c))

    roots = [(0.4 + 0.9j) ** k for k in range(n)]
    for _ in range(iterations):
        roots = [r - p(r) / functools.reduce(lambda a, b: a * b, [r - q for j, q in enumerate(roots) if j != i], 1)
                 for i, r in enumerate(roots)]
    return sorted(roots, key=abs)


def axis_cubic_roots(axis, kp, kd, ki):
    """One axis of the PID loop in continuous time about level:
    I th'' = -b th' + I (-k_d th' - k_p e - k_i int e) with the intrinsic error, whose small-angle
    gain is 2 (MODEL.md), gives s^3 + (k_d + b/I) s^2 + 2 k_p s + 2 k_i."""
    return poly_roots([1.0, kd[axis] + DAMPING[axis] / INERTIA[axis], 2.0 * kp[axis], 2.0 * ki[axis]])


def slowest_axis_poles(doc, axis, n=3):
    """The n slowest poles (s) labelled with the axis, a complex pair counted as two."""
    out = []
    for p in doc["poles"]:
        if p["group"] != AXES[axis] or p["s"] is None:
            continue
        s = complex(p["s"][0], p["s"][1])
        out.append(s)
        if p["pair"]:
            out.append(s.conjugate())
    return sorted(out, key=lambda s: (abs(s), s.imag))[:n]


class AnalysisTest(unittest.TestCase):
    def setUp(self):
        self.srv = ServerProc(BIN).start()
        self.addCleanup(self.srv.remove_dirs)
        self.addCleanup(self.srv.stop)

    def analysis(self, query="", status=200):
        r = self.srv.get("/api/analysis" + ("?" + query if query else ""), timeout=60)
        self.assertEqual(r.status, status, "%s: %s" % (query, r.describe()))
        return r.json

    def put_gains(self, gains):
        r = self.srv.put("/api/gains/pid", {"gains": gains})
        self.assertEqual(r.status, 200, r.describe())
        return r.json

    def assert_matches_cubic(self, doc, kp, kd, ki, axes=(0, 1, 2)):
        for i in axes:
            got = slowest_axis_poles(doc, i)
            want = axis_cubic_roots(i, kp, kd, ki)
            self.assertEqual(len(got), 3, "%s: poles %r" % (AXES[i], got))
            for g, w in zip(got, want):
                self.assertLess(abs(g - w) / abs(w), 0.02, "%s: pole %r, closed form %r" % (AXES[i], g, w))

    def test_level_trim_poles_match_the_closed_form_cubic(self):
        cfg = self.srv.get("/api/config").json
        self.assertEqual(cfg["controllers"]["pid"]["kp"], KP)  # the test's constants are the config's
        self.assertEqual(cfg["vehicle"]["inertia"], INERTIA)
        doc = self.analysis("controller=pid&at=trim")
        self.assertEqual(doc["controller"], "pid")
        self.assertEqual(doc["operating_point"]["kind"], "trim")
        self.assertTrue(doc["stable"])
        self.assertEqual(doc["warnings"], [])
        self.assertEqual(doc["gains"]["kp"], KP)
        self.assertEqual(doc["simulated"], [], "sim defaults to 0")
        self.assert_matches_cubic(doc, KP, KD, KI)
        # Three loops with their margins and Bode data; null is "infinite" (no phase crossing).
        self.assertEqual([l["axis"] for l in doc["loops"]], list(AXES))
        for l in doc["loops"]:
            self.assertIsNone(l["gain_margin_db"])
            self.assertGreater(l["phase_margin_deg"], 30)
            self.assertEqual(len(l["bode"]["w_radps"]), len(l["bode"]["magnitude_db"]))
        # The default: the live controller at the live state with the setpoint it holds.
        live = self.analysis()
        self.assertEqual(live["operating_point"]["kind"], "given")
        self.assertEqual(live["live"]["controller"], "pid")
        self.assertGreaterEqual(live["live"]["t_s"], 0.0)
        # Listed where clients look for routes.
        doc = self.srv.get("/api/openapi.json").json
        names = [p["name"] for p in doc["paths"]["/api/analysis"]["get"]["parameters"]]
        self.assertEqual(names, ["controller", "theta", "sim", "at", "attitude", "speed"])

    def test_a_gain_change_changes_the_poles_returned(self):
        before = self.analysis("at=trim")
        kp = [120, 60, 45]
        self.put_gains({"kp": kp})
        after = self.analysis("at=trim")
        self.assertEqual(after["gains"]["kp"], kp)
        self.assertNotEqual(slowest_axis_poles(after, 0), slowest_axis_poles(before, 0))
        self.assert_matches_cubic(after, kp, KD, KI)
        # The live state sees the acknowledged change too (the snapshot follows the command).
        self.assertEqual(self.analysis()["gains"]["kp"], kp)
        # Another controller: analysed with its live gains from its reset state.
        ad = self.analysis("controller=adaptive&theta=frozen")
        self.assertEqual(ad["controller"], "adaptive")
        self.assertEqual(ad["estimates"], "frozen")
        self.assertEqual(ad["live"]["controller"], "pid")
        self.assertTrue(any("starts from reset" in n for n in ad["operating_point"]["notes"]))

    def test_an_unstable_gain_change_gives_a_warning(self):
        # Gains validation takes any k_d >= 0; at a 1 kHz control rate a roll k_d of 5000 1/s
        # puts the rate pole outside the unit circle (k_d T_c > 2): the sampling destabilises.
        self.put_gains({"kd": [5000, 35, 25]})
        doc = self.analysis("at=trim")
        self.assertFalse(doc["stable"])
        unstable = [w for w in doc["warnings"] if w.startswith("unstable pole")]
        self.assertTrue(unstable, doc["warnings"])
        self.assertIn("roll", unstable[0])
        self.assertTrue(any(p["s"] and p["s"][0] > 0 for p in doc["poles"]))
        # The live state holds the same gains: its analysis warns as well. (The live run need not
        # diverge: at level nothing excites roll, and the torque limit bounds the motion, so a
        # fault, and the 409 of at=live on a faulted run, cannot be relied on here.)
        live = self.analysis()
        self.assertEqual(live["gains"]["kd"], [5000, 35, 25])
        self.assertFalse(live["stable"])
        self.assertTrue(any(w.startswith("unstable pole") for w in live["warnings"]), live["warnings"])
        # Back to the paper's gains: the warning goes.
        self.put_gains({"kd": KD})
        self.assertEqual(self.analysis("at=trim")["warnings"], [])

    def test_a_faulted_live_run_is_no_operating_point(self):
        # Saturation bounds every live gain change, so the diverging run is a scenario (as in
        # test_live_sim's DivergenceLatchesAFaultThatResetClears): a true inertia 250 times
        # below the PID's estimate.
        config = tempfile.mkdtemp(prefix="auvtune-e2e-analysis-config-")
        self.addCleanup(shutil.rmtree, config, True)
        shutil.copytree(CONFIG_DIR, config, dirs_exist_ok=True)
        with open(os.path.join(config, "scenarios", "diverge.json"), "w") as f:
            json.dump({"vehicle": {"inertia": [0.001, 0.001, 0.001]},
                       "controllers": {"pid": {"inertia_estimate": INERTIA}}}, f)
        srv = ServerProc(BIN, args=["--config-dir", config]).start()
        self.addCleanup(srv.remove_dirs)
        self.addCleanup(srv.stop)
        self.assertEqual(srv.put("/api/sim/speed", {"speed": "max"}).status, 200)
        self.assertEqual(srv.post("/api/sim/reset", {"scenario": "diverge"}).status, 200)
        wait_for(lambda: srv.health()["sim"]["fault"], 30, what="the live run to fault")
        r = srv.get("/api/analysis")
        self.assertEqual(r.status, 409, r.describe())
        err = r.json["error"]
        self.assertEqual((err["code"], err["field"]), ("conflict", "at"))
        self.assertIn("at=trim", err["message"])
        # A trim needs no live state: answered, at the faulted run's plant.
        r = srv.get("/api/analysis?at=trim")
        self.assertEqual(r.status, 200, r.describe())

    def test_bad_queries_are_refused_naming_the_field_and_change_nothing(self):
        self.assertEqual(self.srv.post("/api/sim/pause").status, 200)
        config_before = self.srv.get("/api/config").body
        sim_before = self.srv.health()["sim"]
        cases = [
            ("controller=foo", "controller", "valid: pid, adaptive"),
            ("theta=x", "theta", "valid: live, frozen"),
            ("sim=2", "sim", "valid: 0, 1"),
            ("at=now", "at", "valid: live, trim"),
            ("bogus=1", "bogus", "valid: controller, theta, sim, at, attitude, speed"),
            ("token=abc", "token", "valid: controller, theta, sim, at, attitude, speed"),
            ("controller=pid&controller=adaptive", "controller", "twice"),
            ("at=trim&attitude=1,2", "attitude", "pitch in (-90, 90)"),
            ("at=trim&attitude=1,2,3,4", "attitude", "three finite numbers"),
            ("at=trim&attitude=0,nan,0", "attitude", "three finite numbers"),
            ("at=trim&attitude=0,90,0", "attitude", "pitch in (-90, 90)"),
            ("at=trim&attitude=181,0,0", "attitude", "roll and yaw in [-180, 180]"),
            ("at=trim&speed=5.5", "speed", "[-5, 5] m/s"),
            ("at=trim&speed=-6", "speed", "[-5, 5] m/s"),
            ("at=trim&speed=fast", "speed", "[-5, 5] m/s"),
            ("at=trim&speed=inf", "speed", "[-5, 5] m/s"),
            ("attitude=0,10,0", "attitude", "at=trim"),
            ("at=live&speed=1", "speed", "at=trim"),
        ]
        for query, field, fragment in cases:
            err = self.analysis(query, status=400)["error"]
            self.assertEqual(err["field"], field, query)
            self.assertEqual(err["code"], "invalid", query)
            self.assertIn(fragment, err["message"], query)
        err = self.analysis("controller=%zz", status=400)["error"]
        self.assertEqual((err["code"], err["field"]), ("malformed", "query"))
        # Percent-encoded values, as a browser's URLSearchParams writes them, are read.
        doc = self.analysis("at=trim&attitude=0%2C10%2C0&speed=0.5")
        self.assertEqual(doc["operating_point"]["setpoint_deg"], [0.0, 10.0, 0.0])
        self.assertEqual(self.srv.get("/api/config").body, config_before)
        self.assertEqual(self.srv.health()["sim"], sim_before)

    def test_the_live_simulation_keeps_stepping_during_an_analysis(self):
        result = {}

        def ask():
            result["doc"] = self.analysis("sim=1")
            result["end"] = time.monotonic()

        t0 = self.srv.health()["sim"]["t"]
        th = threading.Thread(target=ask)
        th.start()
        seen = []  # the simulation's time while the analysis ran
        while th.is_alive():
            seen.append(self.srv.health()["sim"]["t"])
            time.sleep(0.05)
        th.join()
        self.assertTrue(result["doc"]["simulated"], "sim=1 measures the response on the engine")
        self.assertEqual(len(result["doc"]["simulated"]), 15, "5 frequencies per axis around its crossover")
        self.assertGreater(len(set(seen)), 2, "the sim time did not move during the analysis: %r" % seen)
        self.assertEqual(seen, sorted(seen))
        self.assertGreater(self.srv.health()["sim"]["t"], t0)

    def test_analyses_beyond_the_queue_are_busy_and_the_queue_drains(self):
        answers = []
        lock = threading.Lock()

        def ask():
            r = self.srv.get("/api/analysis?sim=1", timeout=60)
            with lock:
                answers.append(r)

        threads = [threading.Thread(target=ask) for _ in range(8)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        statuses = sorted(r.status for r in answers)
        self.assertTrue(set(statuses) <= {200, 503}, statuses)
        self.assertIn(200, statuses)
        busy = [r for r in answers if r.status == 503]
        self.assertTrue(busy, "8 at once with at most 4 waiting: some must be busy (%r)" % statuses)
        self.assertEqual(busy[0].json["error"]["code"], "busy")
        self.assertEqual(self.analysis()["controller"], "pid")  # the count went back down


def main():
    global BIN
    BIN, args = binary_from_argv(sys.argv, "test_analysis.py")
    prog = unittest.main(argv=args, exit=False, verbosity=2)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
