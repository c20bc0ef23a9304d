import { describe, expect, it } from "vitest";
import { capacityFor, COLUMNS, PLANT_COLUMNS, Telemetry } from "../src/telemetry";
import type { StateBatch } from "../src/protocol";
import { quatFromEulerDeg, rotate, nedToThree, quatNedToThree } from "../src/quat";
import { parseCsv, ringToCsv } from "../src/csv";

// A batch of n samples from t0 at 1 kHz, pitched by thetaDeg, spinning in pitch at q rad/s.
function batch(seq: number, t0: number, n: number, opts: { thetaDeg?: number; adaptive?: boolean; index?: number } = {}): StateBatch {
  const col = <T,>(f: (k: number) => T): T[] => Array.from({ length: n }, (_, k) => f(k));
  const q = quatFromEulerDeg(0, opts.thetaDeg ?? 0, 0);
  const b: StateBatch = {
    type: "state", seq, segment: opts.index ?? 0,
    t: col((k) => Math.round((t0 + k / 1000) * 1000) / 1000),
    contact: col(() => 0),
    metrics: { index: opts.index ?? 0 } as StateBatch["metrics"],
  };
  const cols = b as Record<string, unknown>;
  for (const c of ["phi", "psi", "phi_d", "psi_d", "err_deg", "p", "r", "tau_x", "tau_y", "tau_z", "u", "x", "y", "z"]) cols[c] = col(() => 0);
  cols.theta = col(() => opts.thetaDeg ?? 0);
  cols.theta_d = col(() => opts.thetaDeg ?? 0);
  cols.q = col(() => 0.5);
  cols.x = col((k) => t0 + k / 1000);
  ["qw", "qx", "qy", "qz"].forEach((name, i) => (cols[name] = col(() => q[i])));
  if (opts.adaptive) b.theta_hat = col(() => [1, 2, 3, 4, 5, 6]);
  return b;
}

describe("Telemetry", () => {
  it("takes hello's finished segments only while it holds nothing of its own, then goes on by its rule", () => {
    const seg = (index: number) => ({ index, t_start_s: 5 * index }) as StateBatch["metrics"];
    const fresh = new Telemetry(1000);
    fresh.restoreFinished([seg(0), seg(1), seg(2)]);
    expect(fresh.finishedSegments.map((m) => m.index)).toEqual([0, 1, 2]);
    // The running segment 3 closes when a batch of segment 4 arrives: appended after them.
    fresh.ingest(batch(1, 15, 5, { index: 3 }));
    fresh.ingest(batch(2, 20, 5, { index: 4 }));
    expect(fresh.finishedSegments.map((m) => m.index)).toEqual([0, 1, 2, 3]);
    // A page that has its own samples (a reconnect) keeps its list.
    fresh.restoreFinished([seg(7)]);
    expect(fresh.finishedSegments.map((m) => m.index)).toEqual([0, 1, 2, 3]);
    // At most the history's length, the newest kept.
    const many = new Telemetry(1000);
    many.restoreFinished(Array.from({ length: 20 }, (_, i) => seg(i)));
    expect(many.finishedSegments.length).toBe(12);
    expect(many.finishedSegments[0].index).toBe(8);
    new Telemetry(1000).restoreFinished(undefined); // an older server's hello: nothing happens
  });

  it("sizes its ring for five minutes at the stream rate", () => {
    expect(capacityFor(1000)).toBeGreaterThanOrEqual(300_000);
    expect(capacityFor(1000)).toBeLessThanOrEqual(400_000);
    expect(capacityFor(50)).toBeGreaterThanOrEqual(15_000);
  });

  it("reads the columns the server's hello lists, and names those it does not know", () => {
    const tm = new Telemetry(1000);
    expect(tm.setServerColumns(["t", "theta", "qw", "qx", "qy", "qz", "thrust_1"])).toEqual(["thrust_1"]);
    const b = batch(1, 0, 5, { thetaDeg: 12 });
    (b as Record<string, unknown>).phi = [7, 7, 7, 7, 7];
    tm.ingest(b);
    const i = tm.ring.length - 1;
    expect(tm.ring.valueAt(COLUMNS.indexOf("theta"), i)).toBeCloseTo(12, 5);
    expect(tm.ring.valueAt(COLUMNS.indexOf("phi"), i)).not.toBe(7); // not listed: not read
    const all = new Telemetry(1000);
    all.ingest(b);
    expect(all.ring.valueAt(COLUMNS.indexOf("phi"), all.ring.length - 1)).toBe(7);
  });

  it("stores every column and derives the NED rates", () => {
    const tm = new Telemetry(1000);
    tm.ingest(batch(1, 0, 20, { thetaDeg: 90 }));
    expect(tm.ring.length).toBe(20);
    expect(tm.ring.names).toEqual(COLUMNS);
    // A pitch rate seen from a vehicle pitched 90°: still about NED's east axis.
    const wn = [tm.col("omega_n_x"), tm.col("omega_n_y"), tm.col("omega_n_z")].map((c) => tm.ring.valueAt(c, 19));
    expect(wn[0]).toBeCloseTo(0, 5);
    expect(wn[1]).toBeCloseTo(0.5, 5);
    expect(wn[2]).toBeCloseTo(0, 5);
    expect(Number.isNaN(tm.ring.valueAt(tm.col("theta_hat_0"), 0))).toBe(true);
    tm.ingest(batch(2, 0.02, 20, { adaptive: true }));
    expect(tm.ring.valueAt(tm.col("theta_hat_5"), 39)).toBe(6);
    expect(tm.pose?.t).toBeCloseTo(0.039);
  });

  it("counts seq gaps (batches the server dropped)", () => {
    const tm = new Telemetry(1000);
    tm.ingest(batch(1, 0, 20));
    tm.ingest(batch(4, 0.06, 20));
    expect(tm.gaps).toBe(2);
  });

  it("on a reset keeps the finished run and starts a fresh history", () => {
    const tm = new Telemetry(1000);
    for (let s = 0; s < 100; s++) tm.ingest(batch(s + 1, s * 0.02, 20));
    expect(tm.ring.length).toBe(2000);
    const r = tm.ingest(batch(101, 0, 20));
    expect(r.kind).toBe("append");
    expect(tm.restarts).toBe(1);
    expect(tm.ring.length).toBe(20);
    expect(tm.runs).toHaveLength(1);
    expect(tm.runs[0].t.length).toBeGreaterThan(150);
    expect(tm.runs[0].t.length).toBeLessThanOrEqual(201); // 2 s at 100 Hz
    tm.boundary("reset", 0, "pid"); // the reset event after the stream showed it
    expect(tm.runs).toHaveLength(1);
  });

  it("archives a run at an event once its samples have arrived", () => {
    const tm = new Telemetry(1000);
    for (let s = 0; s < 50; s++) tm.ingest(batch(s + 1, s * 0.02, 20));
    tm.boundary("controller", 1.01, "adaptive"); // the event comes before the samples up to it
    expect(tm.runs).toHaveLength(0);
    tm.ingest(batch(51, 1.0, 20));
    expect(tm.runs).toHaveLength(1);
    expect(tm.runs[0].controller).toBe("pid");
    expect(tm.current.controller).toBe("adaptive");
  });

  it("keeps at most six unpinned runs", () => {
    const tm = new Telemetry(1000);
    for (let s = 0; s < 500; s++) tm.ingest(batch(s + 1, s * 0.02, 20));
    const pinned = tm.keepCurrent("run");
    expect(pinned?.pinned).toBe(true);
    for (let k = 0; k < 9; k++) tm.archive("kept", "pid", k, k + 1);
    expect(tm.runs.filter((r) => !r.pinned)).toHaveLength(6);
    expect(tm.runs.filter((r) => r.pinned)).toHaveLength(1);
  });

  it("keeps the finished segments' final metrics", () => {
    const tm = new Telemetry(1000);
    tm.ingest(batch(1, 0, 20, { index: 0 }));
    tm.ingest(batch(2, 0.02, 20, { index: 1 }));
    expect(tm.finishedSegments.map((m) => m.index)).toEqual([0]);
  });

  it("reads the plant's columns from any batch that has them, listed in hello or not", () => {
    const tm = new Telemetry(1000);
    tm.setServerColumns(["t", "phi", "theta", "psi", "x", "y", "z", "qw", "qx", "qy", "qz"]); // hello: every part off
    tm.ingest(batch(1, 0, 5));
    const c = tm.col("f1");
    expect(tm.ring.allocated(c)).toBe(false);
    expect(tm.pose!.thrust[0]).toBeNaN();
    const b = batch(2, 0.005, 5) as Record<string, unknown>;
    b.f1 = [1, 2, 3, 4, 5];
    b.f6 = [-1, -1, -1, -1, -40];
    b.phi_m = [0.5, 0.5, 0.5, 0.5, 0.5];
    tm.ingest(b as unknown as StateBatch);
    expect(tm.ring.valueAt(c, tm.ring.length - 1)).toBe(5);
    expect(tm.ring.valueAt(c, 0)).toBeNaN(); // before the part was on
    expect(tm.ring.valueAt(tm.col("phi_m"), tm.ring.length - 1)).toBeCloseTo(0.5, 6);
    expect(Array.from(tm.pose!.thrust.slice(0, 6))).toEqual([5, NaN, NaN, NaN, NaN, -40]);
    // switched off again: NaN from then on
    tm.ingest(batch(3, 0.01, 5));
    expect(tm.ring.valueAt(c, tm.ring.length - 1)).toBeNaN();
    expect(PLANT_COLUMNS.every((n) => COLUMNS.includes(n))).toBe(true);
  });

  it("exports only the plant columns that hold numbers", () => {
    const tm = new Telemetry(1000);
    const b = batch(1, 0, 3) as Record<string, unknown>;
    b.tau_dist_y = [0, 5, 5];
    tm.ingest(b as unknown as StateBatch);
    const header = ringToCsv(tm.ring, 0, 3).split("\n")[0].split(",");
    expect(header.at(-1)).toBe("tau_dist_y");
    expect(header).not.toContain("f1");
    expect(header).toContain("theta_hat_0"); // the paper's columns are always there
  });

  it("exports the samples as CSV and reads them back", () => {
    const tm = new Telemetry(1000);
    tm.ingest(batch(1, 0, 20, { thetaDeg: 10 }));
    const csv = ringToCsv(tm.ring, 0, 20);
    const lines = csv.trim().split("\n");
    expect(lines).toHaveLength(21);
    expect(lines[0].startsWith("t,phi,theta,psi")).toBe(true);
    const back = parseCsv(csv);
    expect(back.get("theta")![5]).toBeCloseTo(10, 5);
    expect(back.get("t")![19]).toBeCloseTo(0.019, 9);
  });
});

describe("frames", () => {
  it("maps NED to three.js axes as a proper rotation (north x, up y, east z)", () => {
    expect(nedToThree([1, 0, 0])).toEqual([1, -0, 0]);
    expect(nedToThree([0, 0, 1])).toEqual([0, -1, 0]);
    expect(nedToThree([0, 1, 0])).toEqual([0, -0, 1]);
  });
  it("a 90° yaw turns the nose from north to east in both frames", () => {
    const q = quatFromEulerDeg(0, 0, 90);
    const nose = rotate(q, [1, 0, 0]);
    expect(nose[1]).toBeCloseTo(1);
    const t = quatNedToThree(q);
    const qt: [number, number, number, number] = [t.w, t.x, t.y, t.z];
    const noseThree = rotate(qt, nedToThree([1, 0, 0]));
    const expected = nedToThree(nose);
    noseThree.forEach((v, i) => expect(v).toBeCloseTo(expected[i]));
  });
  it("a positive pitch lifts the nose (up is +y in three)", () => {
    const q = quatFromEulerDeg(0, 30, 0);
    const t = quatNedToThree(q);
    const nose = rotate([t.w, t.x, t.y, t.z], [1, 0, 0]);
    expect(nose[1]).toBeCloseTo(Math.sin(Math.PI / 6));
  });
});
