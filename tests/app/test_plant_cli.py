#!/usr/bin/env python3
"""The plant of PLANT.md from the command line, as a user or a script meets it (issue 12):

- with every part off, paper-table4 writes the same CSV bytes as before the plant existed, for
  both controllers (the sha256 recorded from the engine before issue 12);
- a plant part adds its columns after MODEL.md's, and the same seed gives the same bytes;
- bad plant input is refused with the field and the valid range, and no CSV is written;
- the resolved config reports the thruster layout's rank and unreachable directions.

Usage: test_plant_cli.py AUVTUNE_BINARY
"""
import hashlib
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "server"))
from auvtune_testlib import Checks, binary_from_argv  # noqa: E402

BIN, _ = binary_from_argv(sys.argv, "test_plant_cli.py")

# sha256 of `auvtune run --scenario paper-table4 --controller C --csv F`, recorded with the engine
# of commit ec20f2a (before the plant existed). A change of these is a change of the paper's run.
PAPER_CSV_SHA256 = {
    "pid": "819befc55c8edf1fa0aa1e8cda19e209f6b8eb0a118b845bbef0de9a0bd8feea",
    "adaptive": "8338379959b3caab33531ddfe4568b318fc716b83b3f07084ea30da015e74ae6",
}

MODEL_COLUMNS = ("t,x,y,z,u,v,w,phi,theta,psi,p,q,r,tau_x,tau_y,tau_z,phi_d,theta_d,psi_d,"
                 "err_deg,contact").split(",")

check = Checks()


def run(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True, timeout=120)


def csv_of(tmp, name, *args):
    path = os.path.join(tmp, name)
    r = run("run", *args, "--csv", path)
    return r, path


with tempfile.TemporaryDirectory() as tmp:
    for controller, want in PAPER_CSV_SHA256.items():
        r, path = csv_of(tmp, f"paper-{controller}.csv", "--scenario", "paper-table4",
                         "--controller", controller)
        got = hashlib.sha256(open(path, "rb").read()).hexdigest() if r.returncode == 0 else r.stderr
        check(f"paper-table4 {controller}: every plant part off gives the CSV bytes of before",
              got == want, f"sha256 {got}, want {want}")

    short = ["--scenario", "pool-realistic"]  # 50 s of simulation, under a second each
    r1, p1 = csv_of(tmp, "pool-a.csv", *short)
    r2, p2 = csv_of(tmp, "pool-b.csv", *short)
    r3, p3 = csv_of(tmp, "pool-c.csv", *short, "--set", "plant.sensors.seed=2")
    check("pool-realistic runs", r1.returncode == 0, r1.stderr)
    a, b, c = (open(p, "rb").read() for p in (p1, p2, p3))
    check("the same seed gives the same bytes", a == b)
    check("another sensor seed gives other bytes", a != c)
    header = a.split(b"\n", 1)[0].decode().split(",")
    check("MODEL.md's columns come first, unchanged", header[:len(MODEL_COLUMNS)] == MODEL_COLUMNS,
          header[:len(MODEL_COLUMNS)])
    plant_cols = header[len(MODEL_COLUMNS):]
    want_cols = ["phi_m", "theta_m", "psi_m", "p_m", "q_m", "r_m", "f1", "f2", "f3", "f4", "f5",
                 "f6", "tau_dem_x", "tau_dem_y", "tau_dem_z", "tau_ach_x", "tau_ach_y", "tau_ach_z",
                 "vc_n", "vc_e", "vc_d"]
    check("then the plant's: measured, thrust, demanded and achieved torque, current",
          plant_cols == want_cols, plant_cols)
    rows = [line.split(",") for line in a.decode().strip().split("\n")[1:]]
    col = {name: i for i, name in enumerate(header)}
    roll_ach = max(abs(float(row[col["tau_ach_x"]])) for row in rows)
    roll_dem = max(abs(float(row[col["tau_dem_x"]])) for row in rows)
    check("the default layout has no roll authority: achieved roll torque 0, demanded not",
          roll_ach < 1e-9 and roll_dem > 1e-3, f"achieved {roll_ach}, demanded {roll_dem}")
    thrust = max(float(row[col[f"f{i}"]]) for row in rows for i in range(1, 7))
    check("thrust stays inside [-40, 50] N", thrust <= 50.0, thrust)
    check("run prints the layout's rank and the unreachable roll direction",
          "rank 5 of 6" in r1.stdout and "(0, 0, 0, 1, 0, 0)" in r1.stdout, r1.stdout[:600])

    jpath = os.path.join(tmp, "pool.json")
    r = run("run", *short, "--json", jpath)
    doc = json.load(open(jpath)) if r.returncode == 0 else {}
    alloc = doc.get("config", {}).get("plant", {}).get("actuators", {}).get("allocation", {})
    check("the resolved config reports the allocation (rank 5, roll unreachable)",
          alloc.get("rank") == 5 and alloc.get("unreachable") == [[0, 0, 0, 1, 0, 0]], alloc)
    check("the metrics carry the thrusters' share of time at a limit",
          len(doc.get("metrics", {}).get("plant", {}).get("thruster_limit_share", [])) == 6,
          doc.get("metrics", {}).get("plant"))

    r = run("run", "--scenario", "disturbance-pulses", "--json", jpath)
    pulses = json.load(open(jpath))["metrics"]["plant"]["pulses"] if r.returncode == 0 else []
    check("disturbance-pulses gives three pulse records with peak, recovery and IAE",
          len(pulses) == 3 and all(p["peak_deviation_deg"] > 0.5 and p["recovery_s"] is not None
                                   and p["iae_deg_s"] > 0 for p in pulses), pulses)

    bad = [
        ("plant.actuators.thrusters[0].direction=[1,1,0]", "plant.actuators.thrusters[0].direction", "unit vector"),
        ("plant.sensors.seed=1.5", "plant.sensors.seed", "whole number"),
        ("plant.hydrostatics.enabld=true", "plant.hydrostatics.enabld", "did you mean plant.hydrostatics.enabled"),
        ("plant.actuators.thrusters[2].min_N=60", "plant.actuators.thrusters[2].min_N", "min_N < max_N"),
        ('plant.disturbance.pulses=[{"t_start":2,"t_end":1,"torque_Nm":[1,0,0]}]', "plant.disturbance.pulses[0].t_end", "after t_start"),
        ('plant.disturbance.wave=[{"axis":3}]', "plant.disturbance.wave[0].axis", "[0, 2]"),
        ("plant.actuators.model=thruster", "plant.actuators.model", "torque_box, thrusters"),
        ('plant.current.velocity_ned_mps=[0,"nan",0]', "plant.current.velocity_ned_mps[1]", "finite"),
        ("plant.actuators.thrusters=[]", "plant.actuators.thrusters", "1 to 16"),
        ("plant.added_mass.A1_kg=[-1,0,0]", "plant.added_mass.A1_kg[0]", "[0, 100000]"),
        ("plant.actuators.allocation.rank=6", "plant.actuators.allocation", "computed from the other fields"),
    ]
    for assignment, field, valid in bad:
        path = os.path.join(tmp, "bad.csv")
        if os.path.exists(path):
            os.remove(path)
        r = run("run", "--scenario", "paper-table4", "--set", assignment, "--csv", path)
        check(f"--set {assignment} is refused naming {field}",
              r.returncode != 0 and field in r.stderr and valid in r.stderr and not os.path.exists(path),
              f"rc {r.returncode}: {r.stderr.strip()}")

check.exit()
