// The comparison of runs (issue 16): per segment, each run's metrics and its delta from the
// first run, and the verdict of `auvtune compare` (io/metrics_tables.cpp, compare_tables),
// computed the same way from the same per-segment metrics. Pure: the panel draws it.

import type { SegmentMetrics } from "./protocol";

/** One run as the comparison sees it: an experiment or a kept run. */
export interface CompareRun {
  key: string; // "exp:ID" or "kept:N"
  label: string;
  controller: string;
  scenario: string;
  gains: Record<string, unknown> | null;
  segments: SegmentMetrics[];
}

export interface MetricDef {
  key: string;
  label: string;
  unit: string;
  digits: number;
  /** The value of a segment; null for "not settled", undefined for "n/a" (no step). */
  get: (s: SegmentMetrics) => number | null | undefined;
  better: "lower" | "higher";
}

/** Any axis of the segment has a step (the CLI's any_axis_defined). */
export function anyAxisDefined(s: SegmentMetrics): boolean {
  return s.axes.roll.defined || s.axes.pitch.defined || s.axes.yaw.defined;
}

const stepOnly = (f: (s: SegmentMetrics) => number | null) => (s: SegmentMetrics) => (anyAxisDefined(s) ? f(s) : undefined);

/** The columns of the CLI's comparison table, in its order. */
export const METRICS: readonly MetricDef[] = [
  { key: "settling_2pct_s", label: "settle 2 %", unit: "s", digits: 3, get: stepOnly((s) => s.settling_2pct_s), better: "lower" },
  { key: "settling_5pct_s", label: "settle 5 %", unit: "s", digits: 3, get: stepOnly((s) => s.settling_5pct_s), better: "lower" },
  { key: "max_overshoot_pct", label: "overshoot", unit: "%", digits: 1, get: stepOnly((s) => s.max_overshoot_pct), better: "lower" },
  { key: "geodesic_iae_deg_s", label: "IAE", unit: "deg s", digits: 2, get: (s) => s.geodesic_iae_deg_s, better: "lower" },
  { key: "control_energy_N2m2s", label: "energy", unit: "N² m² s", digits: 1, get: (s) => s.control_energy_N2m2s, better: "lower" },
  { key: "peak_torque_Nm", label: "peak |τ|", unit: "N m", digits: 1, get: (s) => s.peak_torque_Nm, better: "lower" },
  { key: "saturated_pct", label: "saturated", unit: "%", digits: 1, get: (s) => 100 * s.saturated_share, better: "lower" },
];

/** printf's "%.Nf"; tiny values keep their sign convention ("-0.000" becomes "0.000"). */
export function fixed(x: number, digits: number): string {
  const s = x.toFixed(digits);
  return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
}

/** A cell as the CLI prints it: a number, "not settled" or "n/a". */
export function cellText(v: number | null | undefined, digits: number): string {
  if (v === undefined) return "n/a";
  if (v === null) return "not settled";
  return fixed(v, digits);
}

export interface SegmentRow {
  index: number;
  t_start_s: number;
  target_deg: [number, number, number];
  /** metric key -> per run: the value and its delta from the first run (null when either is not a number). */
  cells: Record<string, { value: number | null | undefined; delta: number | null }[]>;
}

/**
 * The segments to compare, paired by their index in the schedule: for two whole runs of one
 * schedule that is the CLI's pairing (min(n) segments in order); a kept segment or a run kept
 * from the middle of the live one meets the same segment of the others.
 */
export function pairSegments(runs: readonly CompareRun[]): SegmentMetrics[][] {
  if (!runs.length) return [];
  const byIndex = runs.map((r) => new Map(r.segments.map((s) => [s.index, s])));
  return runs[0].segments.filter((s) => byIndex.every((m) => m.has(s.index))).map((s) => byIndex.map((m) => m.get(s.index)!));
}

/** One row per segment index that every run has. */
export function segmentRows(runs: readonly CompareRun[]): SegmentRow[] {
  const rows: SegmentRow[] = [];
  for (const segs of pairSegments(runs)) {
    const first = segs[0];
    const cells: SegmentRow["cells"] = {};
    for (const m of METRICS) {
      const base = m.get(first);
      cells[m.key] = segs.map((seg) => {
        const v = m.get(seg);
        const delta = typeof v === "number" && typeof base === "number" ? v - base : null;
        return { value: v, delta };
      });
    }
    rows.push({ index: first.index, t_start_s: first.t_start_s, target_deg: first.target_deg, cells });
  }
  return rows;
}

export interface Names {
  /** In the sentence: "the adaptive controller". */
  long: string;
  /** In the tally and means: "adaptive". */
  short: string;
}

/** The CLI's names when the two runs are its two controllers; otherwise the runs' labels. */
export function namesFor(a: CompareRun, b: CompareRun): [Names, Names] {
  if (a.controller === "pid" && b.controller === "adaptive") return [{ long: "the intrinsic PID", short: "PID" }, { long: "the adaptive controller", short: "adaptive" }];
  if (a.controller === "adaptive" && b.controller === "pid") return [{ long: "the adaptive controller", short: "adaptive" }, { long: "the intrinsic PID", short: "PID" }];
  return [{ long: a.label, short: a.label }, { long: b.label, short: b.label }];
}

/**
 * compare_tables' verdict for two runs. The CLI's roles are (P, A) = (pid, adaptive): steps
 * count from P's segments, the tally names A first, and a tie in settled steps goes to the
 * lower mean over the steps both settle. Here P is the PID run when one of them is the PID
 * (so that a PID-vs-adaptive pair reads exactly as `auvtune compare`), else the first.
 */
export function verdict(x: CompareRun, y: CompareRun): string {
  const swap = x.controller !== "pid" && y.controller === "pid";
  const [p, a] = swap ? [y, x] : [x, y];
  const [np, na] = namesFor(p, a);
  let settledP = 0, settledA = 0, defined = 0, both = 0, sumP = 0, sumA = 0;
  for (const [sp, sa] of pairSegments([p, a])) {
    if (!anyAxisDefined(sp)) continue;
    ++defined;
    if (sp.settling_2pct_s !== null) ++settledP;
    if (sa.settling_2pct_s !== null) ++settledA;
    if (sp.settling_2pct_s !== null && sa.settling_2pct_s !== null) {
      ++both;
      sumP += sp.settling_2pct_s;
      sumA += sa.settling_2pct_s;
    }
  }
  const tally = `2 % settling in ${settledA} of ${defined} steps for ${na.long}, ${settledP} of ${defined} for ${np.short === "PID" ? "the PID" : np.long}`;
  const means = both > 0 ? `; mean over the ${both} both settled: ${na.short} ${fixed(sumA / both, 2)} s, ${np.short} ${fixed(sumP / both, 2)} s` : "";
  if (defined === 0) return "no setpoint step in this schedule, nothing to compare";
  if (settledA === 0 && settledP === 0) return "neither controller settles to 2 % in any step";
  if (settledA !== settledP || both === 0 || sumA !== sumP) {
    const aWins = settledA !== settledP ? settledA > settledP : sumA < sumP;
    return `${aWins ? na.long : np.long} settles faster: ${tally}${means}`;
  }
  return `a tie: ${tally}${means}`;
}

/** A gain set in one line: "kp [60, 60, 45] · kd [35, 35, 25] · …" (numbers and words only). */
export function gainsText(g: Record<string, unknown> | null, keys?: readonly string[]): string {
  if (!g) return "gains unknown";
  const parts: string[] = [];
  for (const k of keys ?? Object.keys(g)) {
    const v = g[k];
    if (Array.isArray(v)) parts.push(`${k} [${v.map((x) => (typeof x === "number" ? Number(x.toPrecision(6)) : x)).join(", ")}]`);
    else if (typeof v === "string") parts.push(`${k} ${v}`);
  }
  return parts.join(" · ");
}

/** The keys worth showing of each controller's gains (the ones the gains panel edits). */
export const STAMP_KEYS: Record<string, readonly string[]> = {
  pid: ["kp", "kd", "ki", "error_frame", "inertia_estimate"],
  adaptive: ["kd", "lambda", "gamma", "theta0", "theta_max", "regressor"],
};
