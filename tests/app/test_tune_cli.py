#!/usr/bin/env python3
"""`auvtune tune` from the command line, as a user or a script meets it (issue 13):

- a tune killed with SIGKILL part-way and rerun with the same command ends with the same
  best.json and convergence.csv as an uninterrupted run, and reuses what was done;
- the same seed gives the same evaluations with --jobs 1 and --jobs 2;
- the command ends by re-running the best gains through `auvtune run`'s path and says the re-run
  reproduces the recorded metrics; best.json's set list, given to `auvtune run --set`, gives
  exactly the recorded objective;
- bad specs exit 2 with one line naming the field and create no folder; a folder holding another
  spec is refused naming --out.

Usage: test_tune_cli.py AUVTUNE_BINARY
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "server"))
from auvtune_testlib import Checks, binary_from_argv  # noqa: E402

BIN, _ = binary_from_argv(sys.argv, "test_tune_cli.py")
HERE = os.path.dirname(os.path.abspath(__file__))
TUNE_DIR = os.path.join(HERE, "..", "studies", "tune")

check = Checks()


def run(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True, timeout=300)


def evaluations(folder):
    """Every evaluation by (task, eval), without its timing."""
    out = {}
    with open(os.path.join(folder, "evaluations.jsonl")) as f:
        for line in f:
            j = json.loads(line)
            j.pop("wall_s", None)
            out[(j["task"], j["eval"])] = j
    return out


def read(path):
    with open(path) as f:
        return f.read()


with tempfile.TemporaryDirectory() as tmp:
    # A spec slow enough to be killed part-way: 120 evaluations of the 4 s scenario.
    spec = json.load(open(os.path.join(TUNE_DIR, "small.json")))
    spec["scenarios"] = [os.path.join(os.path.abspath(TUNE_DIR), "short-steps.json")]
    spec["optimizer"]["budget"] = 120
    spec_path = os.path.join(tmp, "spec.json")
    json.dump(spec, open(spec_path, "w"))

    whole = os.path.join(tmp, "whole")
    r = run("tune", spec_path, "--out", whole, "--jobs", "2")
    check("a tune runs to the end", r.returncode == 0, r.stderr)
    check("it re-runs the best gains and says they reproduce",
          "re-run reproduces the recorded metrics exactly: yes" in r.stdout, r.stdout[-2000:])
    check("it prints the table beside the start and the other controller",
          "| pid start | pid tuned | adaptive |" in r.stdout, r.stdout[:2000])
    best = json.load(open(os.path.join(whole, "best.json")))

    # best.json's set list through `auvtune run` gives the objective (mean settling with the
    # 2 s penalty) exactly.
    args = ["run", "--scenario", best["scenarios"][0]["scenario"], "--json", os.path.join(tmp, "run.json")]
    for s in best["set"]:
        args += ["--set", s]
    r = run(*args)
    check("auvtune run takes best.json's set list", r.returncode == 0, r.stderr)
    if r.returncode == 0:
        segs = json.load(open(os.path.join(tmp, "run.json")))["metrics"]["segments"]
        steps = [s for s in segs if s["index"] > 0]
        settle = [s["settling_2pct_s"] if s["settling_2pct_s"] is not None else 2.0 for s in steps]
        mean = sum(settle) / len(settle)
        check("its mean 2 % settling is best.json's objective",
              abs(mean - best["objective"]) <= 1e-12 * max(1.0, mean),
              f"{mean} against {best['objective']}")

    one = os.path.join(tmp, "one")
    r = run("tune", spec_path, "--out", one, "--jobs", "1")
    check("--jobs 1 gives the same evaluations as --jobs 2",
          r.returncode == 0 and evaluations(one) == evaluations(whole), r.stderr)
    check("--jobs 1 gives the same best.json",
          read(os.path.join(one, "best.json")) == read(os.path.join(whole, "best.json")))

    # SIGKILL part-way, then the same command again.
    killed = os.path.join(tmp, "killed")
    p = subprocess.Popen([BIN, "tune", spec_path, "--out", killed, "--jobs", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = os.path.join(killed, "evaluations.jsonl")
    deadline = time.time() + 120
    while time.time() < deadline:
        if os.path.exists(log) and read(log).count("\n") >= 30:
            break
        time.sleep(0.005)
    p.send_signal(signal.SIGKILL)
    p.wait()
    done_before = read(log).count("\n") if os.path.exists(log) else 0
    check("the kill came part-way", 0 < done_before < 120, f"{done_before} evaluations")
    check("no best.json before the end", not os.path.exists(os.path.join(killed, "best.json")))
    r = run("tune", spec_path, "--out", killed, "--jobs", "2")
    check("the rerun finishes", r.returncode == 0, r.stderr)
    check("and reuses what was done", f"({done_before} reused" in r.stdout or
          f"({done_before - 1} reused" in r.stdout, r.stdout[:400])
    check("resume after kill -9: the same best.json",
          read(os.path.join(killed, "best.json")) == read(os.path.join(whole, "best.json")))
    check("resume after kill -9: the same convergence.csv",
          read(os.path.join(killed, "convergence.csv")) == read(os.path.join(whole, "convergence.csv")))
    check("resume after kill -9: the same evaluations", evaluations(killed) == evaluations(whole))

    # Another spec in a folder that holds one.
    spec["optimizer"]["budget"] = 121
    other = os.path.join(tmp, "other.json")
    json.dump(spec, open(other, "w"))
    r = run("tune", other, "--out", whole)
    check("another spec in the folder is refused naming --out",
          r.returncode == 2 and "--out" in r.stderr and "another tune spec" in r.stderr, r.stderr)

    # Bad specs: exit 2, one line naming the field, nothing created.
    bad = {
        "optimizer.budget": {"optimizer": {"budget": -5}},
        "parameters[0].max": {"parameters": [{"path": "controllers.pid.kp", "min": 1, "max": "x"}]},
        "scenarios[0]": {"scenarios": ["no-such-scenario"]},
        "objective[0].metric": {"objective": [{"metric": "run.nope"}]},
        "robust.count": {"robust": {"parameters": [{"path": "vehicle.mass", "distribution":
                                     {"kind": "relative", "percent": 5}}], "count": 0, "seed": 1}},
        "controller": {"controller": "lqr"},
    }
    for field, change in bad.items():
        s = json.load(open(spec_path))
        s.update(change)
        path = os.path.join(tmp, "bad.json")
        json.dump(s, open(path, "w"))
        out = os.path.join(tmp, "bad-out")
        r = run("tune", path, "--out", out)
        check(f"bad {field}: exit 2 naming the field, no folder",
              r.returncode == 2 and field in r.stderr and len(r.stderr.strip().splitlines()) == 1
              and not os.path.exists(out), f"{r.returncode} {r.stderr!r}")
    with open(os.path.join(tmp, "broken.json"), "w") as f:
        f.write("{\"name\": ")
    r = run("tune", os.path.join(tmp, "broken.json"), "--out", os.path.join(tmp, "x"))
    check("a spec that is not JSON: exit 2 saying so", r.returncode == 2 and "not valid JSON" in r.stderr,
          r.stderr)
    r = run("tune", spec_path, "--out", os.path.join(tmp, "y"), "--jobs", "0")
    check("--jobs 0 refused naming --jobs", r.returncode == 2 and "--jobs" in r.stderr, r.stderr)

check.exit()
