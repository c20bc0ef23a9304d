#!/usr/bin/env python3
"""`auvtune analyze` from the command line (issue 14):

- the paper PID at level trim: the table, --json with every number, --out with the four figures
  and analysis.json; the slow roots per axis against the closed-form cubic;
- the adaptive controller at the end of the Table 4 run, Theta-hat frozen and live (the live
  estimates are neutral poles on the unit circle);
- a realistic plant (thrusters with lag, a sensor delay, hydrostatics) linearises, with the
  thrusters and the delayed samples among the states;
- bad flags exit 2 with one line naming the flag, and write no --json and no --out folder.

Usage: test_analyze_cli.py AUVTUNE_BINARY
"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "server"))
from auvtune_testlib import Checks, binary_from_argv  # noqa: E402

BIN, _ = binary_from_argv(sys.argv, "test_analyze_cli.py")
check = Checks()


def run(*args):
    return subprocess.run([BIN, "analyze", *args], capture_output=True, text=True, timeout=300)


def cubic_slowest(a, b, c):
    """The root of s^3 + a s^2 + b s + c nearest 0 (Newton from 0; the three are real here)."""
    s = 0.0
    for _ in range(100):
        s -= (s**3 + a * s * s + b * s + c) / (3 * s * s + 2 * a * s + b)
    return s


with tempfile.TemporaryDirectory() as tmp:
    j_path, out = os.path.join(tmp, "a.json"), os.path.join(tmp, "figs")
    r = run("--scenario", "paper-table4", "--controller", "pid", "--json", j_path, "--out", out, "--no-sim")
    check("paper PID: exit 0 with the pole and margin tables", r.returncode == 0 and "closed-loop poles" in r.stdout
          and "loop broken at the actuators" in r.stdout, r.stderr)
    j = json.load(open(j_path))
    check("json: stable, an equilibrium, three loops", j["stable"] and j["operating_point"]["equilibrium"]
          and [l["axis"] for l in j["loops"]] == ["roll", "pitch", "yaw"], j.get("warnings"))
    inertia, b_lin = [0.2568, 0.3841, 0.3716], [0.291, 0.373, 0.125]
    kp, kd, ki = [60, 60, 45], [35, 35, 25], [10, 10, 5]
    for i, axis in enumerate(["roll", "pitch", "yaw"]):
        want = cubic_slowest(kd[i] + b_lin[i] / inertia[i], 2 * kp[i], 2 * ki[i])
        got = max(p["s"][0] for p in j["poles"] if p["group"] == axis and p["s"] is not None)
        check(f"{axis}: the slowest root {got:.5f} matches the cubic's {want:.5f} to 0.1 %",
              abs(got / want - 1) < 1e-3)
        loop = j["loops"][i]
        check(f"{axis}: a phase margin between 30 and 90 deg and no gain margin (infinite)",
              30 < loop["phase_margin_deg"] < 90 and loop["gain_margin_db"] is None, loop["phase_margin_deg"])
    pngs = sorted(f for f in os.listdir(out) if f.endswith(".png"))
    check("--out: the four figures and analysis.json",
          pngs == ["bode_magnitude.png", "bode_phase.png", "poles.png", "poles_slow.png"]
          and os.path.exists(os.path.join(out, "analysis.json"))
          and all(os.path.getsize(os.path.join(out, f)) > 10000 for f in pngs), pngs)

    for theta, neutral in (("frozen", 0), ("live", 6)):
        r = run("--scenario", "paper-table4", "--controller", "adaptive", "--at", "50", "--theta", theta,
                "--no-sim", "--json", j_path)
        j = json.load(open(j_path)) if r.returncode == 0 else {}
        check(f"adaptive at 50 s, Theta-hat {theta}: {neutral} neutral poles, stable",
              r.returncode == 0 and j["neutral_poles"] == neutral and j["stable"]
              and j["operating_point"]["kind"] == "run", r.stderr + str(j.get("neutral_poles")))

    r = run("--scenario", "paper-table4", "--controller", "pid", "--no-sim", "--json", j_path,
            "--set", "plant.actuators.model=\"thrusters\"", "--set", "plant.sensors.enabled=true",
            "--set", "plant.sensors.delay_samples=2", "--set", "plant.hydrostatics.enabled=true",
            "--attitude-deg", "0,5,0", "--speed", "0.5")
    j = json.load(open(j_path)) if r.returncode == 0 else {"states": []}
    names = [s["name"] for s in j["states"]]
    check("realistic plant: thrusters and delayed samples are states, the trim is an equilibrium",
          r.returncode == 0 and "thruster 1 thrust" in names and "delayed 2: pitch rate" in names
          and j["operating_point"]["equilibrium"], r.stderr)

    bad = {
        "--at": ["--at", "99"],
        "--attitude-deg": ["--attitude-deg", "0,95,0"],
        "--fr-hz": ["--fr-hz", "600"],
        "--fr-amplitude": ["--fr-amplitude", "0"],
        "--theta": ["--theta", "sometimes"],
        "--speed": ["--attitude-deg", "0,0,0", "--speed", "12"],
        "--controller": ["--controller", "lqr"],
    }
    for flag, args in bad.items():
        j_bad, out_bad = os.path.join(tmp, "bad.json"), os.path.join(tmp, "bad-out")
        r = run("--scenario", "paper-table4", *args, "--json", j_bad, "--out", out_bad)
        check(f"bad {flag}: exit 2, one line naming it, nothing written",
              r.returncode == 2 and flag in r.stderr and len(r.stderr.strip().splitlines()) == 1
              and not os.path.exists(j_bad) and not os.path.exists(out_bad), f"{r.returncode} {r.stderr!r}")
    r = run("--scenario", "paper-table4", "--attitude-deg", "1,2")
    check("--attitude-deg with two numbers: exit 2 asking for three", r.returncode == 2 and "3" in r.stderr, r.stderr)
    r = run("--scenario", "paper-table4", "--at", "1", "--attitude-deg", "0,0,0")
    check("--at with --attitude-deg: exit 2 naming --at", r.returncode == 2 and "--at" in r.stderr, r.stderr)

check.exit()
