// What the page knows of the simulation's history: the sample ring the plots read, the latest
// pose for the 3D view, a short trail, the metrics of the running and finished segments, and
// the kept runs that can be overlaid. No DOM here; the tests drive it with made-up batches.

import { ColumnRing } from "./ring";
import { mergeBatch, type MergeResult } from "./merge";
import { rotate, type Quat } from "./quat";
import type { SegmentMetrics, StateBatch } from "./protocol";

/** The most thrusters a layout has (engine/plant_config.hpp, kMaxThrusters). */
export const MAX_THRUSTERS = 16;

/**
 * The columns of the plant's parts (shared/PLANT.md), streamed only while their part is on:
 * the measured attitude and rates (sensors), the thrust per thruster and the demanded and
 * achieved torque (thrusters), the disturbance torque, the water current. Stored lazily (no
 * memory until the first number), read from every batch that has them.
 */
export const PLANT_COLUMNS = [
  "phi_m", "theta_m", "psi_m", "p_m", "q_m", "r_m",
  "f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8", "f9", "f10", "f11", "f12", "f13", "f14", "f15", "f16",
  "tau_dem_x", "tau_dem_y", "tau_dem_z", "tau_ach_x", "tau_ach_y", "tau_ach_z",
  "tau_dist_x", "tau_dist_y", "tau_dist_z", "vc_n", "vc_e", "vc_d",
] as const;

/** Stored columns besides t, in CSV order. theta_hat_k follows Θ = (Ixx, a_p, Iyy, a_q, Izz, a_r). */
export const COLUMNS = [
  "phi", "theta", "psi", "phi_d", "theta_d", "psi_d", "err_deg",
  "p", "q", "r", "omega_n_x", "omega_n_y", "omega_n_z",
  "tau_x", "tau_y", "tau_z",
  "theta_hat_0", "theta_hat_1", "theta_hat_2", "theta_hat_3", "theta_hat_4", "theta_hat_5",
  "u", "x", "y", "z", "qw", "qx", "qy", "qz", "contact", "segment",
  ...PLANT_COLUMNS,
] as const;
export type Column = (typeof COLUMNS)[number];

/** Thrust column of thruster i (0-based). */
export const thrustColumn = (i: number): Column => `f${i + 1}` as Column;

/** Straight from the batch (same name) until the server's hello says which columns it sends;
 * the rest are derived in ingest. */
const DIRECT: readonly Column[] = [
  "phi", "theta", "psi", "phi_d", "theta_d", "psi_d", "err_deg", "p", "q", "r",
  "tau_x", "tau_y", "tau_z", "u", "x", "y", "z", "qw", "qx", "qy", "qz", "contact",
];

const isColumn = (name: string): name is Column => (COLUMNS as readonly string[]).includes(name);
const isPlant = (name: string): boolean => (PLANT_COLUMNS as readonly string[]).includes(name);

export const MAX_WINDOW_S = 300;

/** Ring size for five minutes of samples at the stream rate, with a little slack. */
export function capacityFor(rateHz: number): number {
  const r = Number.isFinite(rateHz) && rateHz > 0 ? rateHz : 1000;
  return Math.min(400_000, Math.ceil(MAX_WINDOW_S * r * 1.05) + 1024);
}

/** Columns kept of a finished run (decimated to at most KEEP_RATE_HZ). */
export const KEPT_COLUMNS: readonly Column[] = ["phi", "theta", "psi", "err_deg", "p", "q", "r", "tau_x", "tau_y", "tau_z"];
const KEEP_RATE_HZ = 100;
const KEEP_MAX_ROWS = MAX_WINDOW_S * KEEP_RATE_HZ;

export interface KeptRun {
  id: number;
  label: string;
  kind: string; // what started it: connect, reset, schedule, setpoint, controller, experiment, kept
  controller: string;
  t0: number; // sim time it started
  t1: number | null; // sim time it ended; null while it runs
  pinned: boolean;
  overlay: boolean;
  t: Float64Array; // run-relative
  cols: Map<Column, Float32Array>;
}

export interface Pose {
  t: number;
  pos: [number, number, number];
  q: Quat;
  qd: Quat | null; // desired attitude from the Euler setpoint columns
  contact: boolean;
  /** Thrust per thruster (N), MAX_THRUSTERS long, NaN where not streamed (torque box). */
  thrust: Float32Array;
}

const MAX_UNPINNED = 6;
const MAX_RUNS = 12;
const TRAIL_LEN = 300;
const TRAIL_DT = 0.05;
const SEGMENT_HISTORY = 12;

export class Telemetry {
  ring: ColumnRing;
  lastSeq = -1;
  batches = 0;
  samples = 0;
  restarts = 0;
  dropped = 0;
  gaps = 0; // seq gaps seen (batches the server dropped for us)
  metrics: SegmentMetrics | null = null;
  segment = -1;
  finishedSegments: SegmentMetrics[] = [];
  pose: Pose | null = null;
  trail: [number, number, number][] = [];
  private lastTrailT = -Infinity;
  runs: KeptRun[] = [];
  current: { kind: string; controller: string; t0: number; label: string };
  private pendingArchive: { kind: string; controller: string; t0: number; t1: number; label: string }[] = [];
  private nextRunId = 1;
  private readonly row = new Float64Array(COLUMNS.length);
  private readonly colIndex: Record<string, number> = {};
  version = 0; // bumps on every change the plots must redraw for
  runsVersion = 0;

  constructor(rateHz = 1000) {
    this.ring = new ColumnRing(COLUMNS, capacityFor(rateHz), PLANT_COLUMNS);
    COLUMNS.forEach((c, i) => (this.colIndex[c] = i));
    this.current = { kind: "connect", controller: "pid", t0: 0, label: "" };
  }

  col(name: Column): number {
    return this.colIndex[name];
  }

  /** A new stream rate: a ring of the right size (history is kept up to its capacity). */
  resize(rateHz: number): void {
    const cap = capacityFor(rateHz);
    if (cap === this.ring.capacity) return;
    const old = this.ring;
    const keep = Math.min(old.length, cap);
    const next = new ColumnRing(COLUMNS, cap, PLANT_COLUMNS);
    const row = new Float64Array(COLUMNS.length);
    for (let i = old.length - keep; i < old.length; i++) {
      for (let c = 0; c < COLUMNS.length; c++) row[c] = old.valueAt(c, i);
      next.push(old.tAt(i), row);
    }
    this.ring = next;
    this.version++;
  }

  /** A new connection: seq starts again. */
  connected(controller: string, t: number): void {
    this.lastSeq = -1;
    if (this.ring.length === 0) this.current = { kind: "connect", controller, t0: t, label: "" };
  }

  /** The segments the live run closed before this page connected (hello's `finished_segments`,
   * kept by the server by this page's own rule): taken only by a page that holds no samples yet,
   * so that a reload shows them again; a page that ran along keeps its own list. */
  restoreFinished(segments: readonly SegmentMetrics[] | undefined): void {
    if (!segments || this.ring.length > 0 || this.finishedSegments.length > 0) return;
    this.finishedSegments = segments.slice(-SEGMENT_HISTORY);
  }

  /** The batch columns the server's hello lists (its one table of sample columns): those the
   * page stores are read from each batch. Returns the names it does not know (new columns).
   * The plant's columns come and go with their parts (a plant change, a reset to another
   * scenario): they are read from every batch that carries them, listed or not. */
  setServerColumns(names: readonly string[]): string[] {
    this.direct = names.filter(isColumn).filter((n) => n !== "segment" && !isPlant(n));
    return names.filter((n) => !isColumn(n) && n !== "t");
  }

  private direct: readonly Column[] = DIRECT;

  ingest(b: StateBatch): MergeResult {
    if (this.lastSeq >= 0 && b.seq > this.lastSeq + 1) this.gaps += b.seq - this.lastSeq - 1;
    const cols = this.direct.map((name) => [this.colIndex[name], b[name] as number[] | undefined] as const);
    for (const name of PLANT_COLUMNS) cols.push([this.colIndex[name], b[name] as number[] | undefined]);
    const th = b.theta_hat;
    const row = this.row;
    const ci = this.colIndex;
    const read = (k: number, out: Float64Array) => {
      for (const [c, arr] of cols) out[c] = arr ? arr[k] : NaN;
      for (let j = 0; j < 6; j++) out[ci.theta_hat_0 + j] = th ? th[k][j] : NaN;
      // Fig. 6's NED angular velocity: ω_N = R(q) ω_B.
      const w = rotate([out[ci.qw], out[ci.qx], out[ci.qy], out[ci.qz]], [out[ci.p], out[ci.q], out[ci.r]]);
      out[ci.omega_n_x] = w[0];
      out[ci.omega_n_y] = w[1];
      out[ci.omega_n_z] = w[2];
      out[ci.segment] = b.segment;
    };
    let res = mergeBatch(this.ring, this.lastSeq, { seq: b.seq, t: b.t, read });
    if (res.kind === "restart") {
      // The clock went back (a reset): keep what ran, start a fresh history.
      this.flushArchives(true);
      this.finishRun(this.ring.lastT + 1e-9, true);
      this.ring.clear();
      this.trail = [];
      this.lastTrailT = -Infinity;
      this.finishedSegments = [];
      this.segment = -1;
      this.restarts++;
      this.current = { kind: "reset", controller: this.current.controller, t0: b.t[0], label: "" };
      res = mergeBatch(this.ring, -1, { seq: b.seq, t: b.t, read });
    }
    this.lastSeq = Math.max(this.lastSeq, b.seq);
    this.batches++;
    if (res.kind === "append" || res.kind === "insert") {
      this.samples += res.added;
      this.version++;
    }
    // Segment bookkeeping: the metrics of a segment are final when the next one starts.
    if (b.metrics) {
      if (this.metrics && b.metrics.index !== this.metrics.index) this.pushFinished(this.metrics);
      this.metrics = b.metrics;
    }
    this.segment = b.segment;
    const n = b.t.length;
    if (n > 0 && this.ring.length > 0 && res.kind === "append") {
      const k = n - 1;
      read(k, row);
      const t = b.t[k];
      const thrust = new Float32Array(MAX_THRUSTERS);
      for (let j = 0; j < MAX_THRUSTERS; j++) thrust[j] = row[ci.f1 + j];
      this.pose = {
        t,
        pos: [row[ci.x], row[ci.y], row[ci.z]],
        q: [row[ci.qw], row[ci.qx], row[ci.qy], row[ci.qz]],
        qd: null,
        contact: row[ci.contact] > 0.5,
        thrust,
      };
      for (let j = 0; j < n; j++) {
        const tj = b.t[j];
        if (tj - this.lastTrailT >= TRAIL_DT) {
          this.lastTrailT = tj;
          this.trail.push([(b.x as number[])[j], (b.y as number[])[j], (b.z as number[])[j]]);
          if (this.trail.length > TRAIL_LEN) this.trail.shift();
        }
      }
    }
    this.flushArchives(false);
    return res;
  }

  private pushFinished(m: SegmentMetrics): void {
    this.finishedSegments.push(m);
    if (this.finishedSegments.length > SEGMENT_HISTORY) this.finishedSegments.shift();
  }

  /**
   * Something started a new run at sim time t (an event: reset, schedule, setpoint,
   * controller). The finished one is archived once its samples up to t have arrived.
   */
  boundary(kind: string, t: number, controller: string, label = ""): void {
    if (kind === "reset" && this.current.kind === "reset" && Math.abs(this.current.t0 - t) < 0.5) {
      this.current.controller = controller; // the restart was already seen in the stream
      return;
    }
    this.finishRun(t, false);
    this.current = { kind, controller, t0: t, label };
    this.runsVersion++;
  }

  private finishRun(t1: number, now: boolean): void {
    const c = this.current;
    if (!(t1 - c.t0 > 0.5)) return; // too short to compare anything
    this.pendingArchive.push({ ...c, t1 });
    if (now) this.flushArchives(true);
  }

  private flushArchives(force: boolean): void {
    while (this.pendingArchive.length) {
      const p = this.pendingArchive[0];
      if (!force && !(this.ring.lastT >= p.t1)) return;
      this.pendingArchive.shift();
      this.archive(p.kind, p.controller, p.t0, p.t1, p.label);
    }
  }

  /** Copies [t0, t1) of the ring into a kept run (at most 100 Hz). */
  archive(kind: string, controller: string, t0: number, t1: number, label = "", pinned = false): KeptRun | null {
    const ring = this.ring;
    const i0 = ring.lowerBound(t0);
    const i1 = ring.lowerBound(t1);
    if (i1 - i0 < 2) return null;
    const span = ring.tAt(i1 - 1) - ring.tAt(i0);
    const rate = (i1 - i0 - 1) / Math.max(span, 1e-9);
    const stride = Math.max(1, Math.round(rate / KEEP_RATE_HZ), Math.ceil((i1 - i0) / KEEP_MAX_ROWS));
    const n = Math.ceil((i1 - i0) / stride);
    const t = new Float64Array(n);
    const cols = new Map<Column, Float32Array>();
    for (const name of KEPT_COLUMNS) cols.set(name, new Float32Array(n));
    const start = ring.tAt(i0);
    for (let k = 0, i = i0; k < n; k++, i += stride) {
      t[k] = ring.tAt(i) - start;
      for (const name of KEPT_COLUMNS) cols.get(name)![k] = ring.valueAt(this.colIndex[name], i);
    }
    return this.addRun({ kind, controller, t0: start, t1: ring.tAt(i1 - 1), pinned, overlay: false, t, cols, label });
  }

  /** Keeps a run; the oldest unpinned ones go beyond six. */
  addRun(r: Omit<KeptRun, "id" | "label"> & { label?: string }): KeptRun {
    const id = this.nextRunId++;
    const label =
      r.label ||
      `#${id} ${r.controller} ${r.kind} t=${r.t0.toFixed(1)}–${(r.t1 ?? r.t0).toFixed(1)} s`;
    const run: KeptRun = { ...r, id, label };
    this.runs.push(run);
    const unpinned = this.runs.filter((x) => !x.pinned);
    if (unpinned.length > MAX_UNPINNED) {
      const drop = unpinned[0];
      this.runs = this.runs.filter((x) => x !== drop);
    }
    if (this.runs.length > MAX_RUNS) this.runs = this.runs.slice(this.runs.length - MAX_RUNS); // bounded, pinned or not
    this.runsVersion++;
    return run;
  }

  removeRun(id: number): void {
    this.runs = this.runs.filter((r) => r.id !== id);
    this.runsVersion++;
  }

  /** Keeps the running one so far (or the running segment), pinned. */
  keepCurrent(what: "run" | "segment"): KeptRun | null {
    const t1 = this.ring.lastT + 1e-9;
    if (what === "segment" && this.metrics) {
      const liveStart = this.current.t0;
      const segStart = Math.max(liveStart, this.segmentStart());
      return this.archive("segment", this.current.controller, segStart, t1, "", true);
    }
    return this.archive("kept", this.current.controller, this.current.t0, t1, "", true);
  }

  /** Sim time the running segment started (from the segment column). */
  segmentStart(): number {
    const ring = this.ring;
    const c = this.colIndex.segment;
    let i = ring.length - 1;
    if (i < 0) return NaN;
    const s = ring.valueAt(c, i);
    while (i > 0 && ring.valueAt(c, i - 1) === s) i--;
    return ring.tAt(i);
  }
}
