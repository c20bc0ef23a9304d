// Number formats of the dashboard's tables and axes, kept apart from the DOM so that they are
// unit-tested: metrics at a fixed number of decimals (an overshoot of 4.29e-12 % is 0.0, not an
// exponent), "n/a" against "not settled", and tick labels that never lose digits.

import type { SegmentMetrics } from "./protocol";

/**
 * A metric at `digits` decimals. Values that round to zero print as zero ("0.0"), very large
 * ones in exponent form so that a cell stays narrow; null, undefined and non-finite as "–".
 */
export function fmtMetric(x: number | null | undefined, digits = 3): string {
  if (x === null || x === undefined || !Number.isFinite(x)) return "–";
  if (Math.abs(x) >= 1e6) return x.toExponential(2);
  const s = x.toFixed(digits);
  // toFixed keeps the sign of -1e-9 ("-0.000"): a tiny negative is zero as well.
  return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
}

/**
 * A settling time, or why there is none: "n/a" when the segment has no step on any axis to
 * settle from (segment 0 of a schedule starting level), "not settled" when it has one and the
 * response has not (yet) stayed inside the band. The live table and the experiments' use this
 * one rule, so segment 0 reads the same in both.
 */
export function settleText(s: number | null | undefined, anyStep: boolean, digits = 3): string {
  if (s === null || s === undefined || !Number.isFinite(s)) return anyStep ? "not settled" : "n/a";
  return fmtMetric(s, digits);
}

/** Whether a segment's metrics have a step on any axis (SegmentMetrics.axes[...].defined). */
export function hasStep(m: { axes?: Record<string, { defined: boolean }> }): boolean {
  return Object.values(m.axes ?? {}).some((a) => a.defined);
}

/**
 * Tick labels for evenly spaced values: as many decimals as the spacing needs and no more, so
 * that 0.00005 steps read "5e-5" steps rather than losing their leading digits, and every label
 * of an axis has the same form. Exponent form for spacings below 1e-4 and values from 1e5 up.
 */
export function tickLabels(vals: readonly number[]): string[] {
  if (!vals.length) return [];
  const step = vals.length > 1 ? Math.abs(vals[1] - vals[0]) : Math.abs(vals[0]) || 1;
  const big = Math.max(...vals.map((v) => Math.abs(v)));
  if (big >= 1e5 || (step > 0 && step < 1e-4)) {
    // Enough significant digits that neighbours differ.
    const sig = step > 0 && big > 0 ? Math.min(6, Math.max(1, Math.ceil(Math.log10(big / step) + 1e-9) + 1)) : 2;
    return vals.map((v) => (v === 0 ? "0" : v.toExponential(sig - 1).replace(/\.?0+e/, "e").replace("e+", "e")));
  }
  // The fewest decimals that write the spacing exactly (2.5 needs one, 0.02 two, 50 none).
  let decimals = 0;
  while (decimals < 6 && step > 0) {
    const scaled = step * 10 ** decimals;
    if (Math.abs(scaled - Math.round(scaled)) < 1e-6 * scaled) break;
    decimals++;
  }
  return vals.map((v) => {
    const s = v.toFixed(decimals);
    return /^-0\.?0*$/.test(s) ? s.slice(1) : s;
  });
}

/** The width in CSS pixels a y axis needs for its labels: about 7 px per character at 11 px. */
export function axisWidthPx(labels: readonly (string | null)[] | null, min = 36): number {
  const longest = Math.max(0, ...(labels ?? []).map((l) => (l ?? "").length));
  return Math.max(min, Math.ceil(longest * 7 + 16));
}

// The metrics tables' columns (short headings, with what they mean as the tooltip), shared by
// the live panel and the experiments so that a segment reads the same in both.
export const AXIS_COLUMNS: [string, string][] = [
  ["axis", "Euler angle"], ["step °", "size of the step"], ["rise s", "10-90 % rise time"], ["OS %", "overshoot"],
  ["2 % s", "settling time into 2 % of the step, from the step"], ["5 % s", "settling time into 5 %, from the step"],
  ["IAE °s", "integral of the absolute error"], ["ss °", "steady-state error"],
];
export const SEGMENT_COLUMNS: [string, string][] = [
  ["seg", "segment, and when it started"], ["target °", "(φ, θ, ψ) of the step"], ["2 % s", "settling time into 2 %, from the step"],
  ["5 % s", "settling time into 5 %, from the step"], ["OS %", "largest overshoot of the three axes"],
  ["geo IAE", "integral of the geodesic error [° s]"], ["peak τ", "largest |τ| component [N m]"],
];

/** One segment's row of the finished-segments and experiments tables. "n/a": no step to settle (segment 0). */
export function segmentRow(s: SegmentMetrics, name: string): string[] {
  const step = hasStep(s);
  return [name, `(${s.target_deg.map((x) => fmtMetric(x, 0)).join(", ")})`, settleText(s.settling_2pct_s, step), settleText(s.settling_5pct_s, step),
    fmtMetric(s.max_overshoot_pct, 1), fmtMetric(s.geodesic_iae_deg_s, 2), fmtMetric(s.peak_torque_Nm, 1)];
}
