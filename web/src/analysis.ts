// The linear analysis of the live loop (issue 14; PROTOCOL.md "Analysis"): the query the
// Analysis panel sends, GET /api/analysis's document read and checked, the warning decision,
// the formatting of "infinite" (JSON null), and the pole map's scale. Pure: no DOM.

export const AXES = ["roll", "pitch", "yaw"] as const;
export type Axis = (typeof AXES)[number];

// The margins a tuned loop is expected to keep: the server's thresholds (studies/analysis).
export const MIN_GAIN_MARGIN_DB = 6;
export const MIN_PHASE_MARGIN_DEG = 30;

export interface AnalysisOptions {
  controller: "live" | "pid" | "adaptive";
  theta: "live" | "frozen";
  at: "live" | "trim";
  sim: boolean;
}

/** The query string of GET /api/analysis: defaults left out, so the URL says what was chosen. */
export function analysisQuery(o: AnalysisOptions): string {
  const q = new URLSearchParams();
  if (o.controller !== "live") q.set("controller", o.controller);
  if (o.theta !== "live") q.set("theta", o.theta);
  if (o.at !== "live") q.set("at", o.at);
  if (o.sim) q.set("sim", "1");
  const s = q.toString();
  return `/api/analysis${s ? `?${s}` : ""}`;
}

export interface Pole {
  re: number; // s = ln z / T_c, 1/s; -Infinity for z = 0 (a state the next sample forgets)
  im: number;
  wn_radps: number;
  zeta: number;
  tau_s: number | null; // null: Re(s) >= 0 (no decay)
  pair: boolean; // one of a complex pair: the server lists only the upper one
  dominant: string;
  group: string;
  participation: number;
  z_abs: number; // |z|: > 1 is unstable
}

export interface Loop {
  axis: Axis;
  // null in the document is "none": infinite for a margin, no crossover for its frequency.
  gain_margin_db: number | null;
  gain_margin_w_radps: number | null;
  phase_margin_deg: number | null;
  crossover_w_radps: number | null;
  delay_margin_s: number | null;
  disk_alpha: number;
  disk_gain_margin_db: number | null;
  disk_phase_margin_deg: number;
  saturated: boolean;
  bode: { w_radps: number[]; magnitude_db: number[]; phase_deg: number[] };
}

export interface Analysis {
  controller: string;
  estimates: string;
  kind: string; // "given" (the live state) or "trim"
  setpoint_deg: number[];
  notes: string[];
  poles: Pole[];
  stable: boolean;
  loops: Loop[];
  simulated: { axis: string; frequency_hz: number; agrees: boolean; note: string }[];
  warnings: string[];
  live_t_s: number | null;
  gains: Record<string, unknown>;
}

type Obj = Record<string, unknown>;

function obj(v: unknown, what: string): Obj {
  if (typeof v !== "object" || v === null || Array.isArray(v)) throw new Error(`${what} is not an object`);
  return v as Obj;
}
function num(v: unknown, what: string): number {
  if (typeof v !== "number" || !Number.isFinite(v)) throw new Error(`${what} is not a number`);
  return v;
}
function numOrNull(v: unknown, what: string): number | null {
  return v === null || v === undefined ? null : num(v, what);
}
function nums(v: unknown, what: string): number[] {
  if (!Array.isArray(v)) throw new Error(`${what} is not a list`);
  // JSON has no infinity: the server writes an infinite |L| (a pole on the unit circle) as null.
  return v.map((x) => (x === null ? NaN : num(x, what)));
}

/** GET /api/analysis's document, checked: a server of another version fails here, by name. */
export function parseAnalysis(doc: unknown): Analysis {
  const d = obj(doc, "the analysis");
  const op = obj(d.operating_point, "operating_point");
  if (!Array.isArray(d.poles)) throw new Error("poles is not a list");
  const poles = d.poles.map((p, i): Pole => {
    const q = obj(p, `poles[${i}]`);
    const z = nums(q.z, `poles[${i}].z`);
    const s = q.s === null ? null : nums(q.s, `poles[${i}].s`);
    return {
      re: s ? s[0] : -Infinity, im: s ? s[1] : 0,
      wn_radps: typeof q.wn_radps === "number" ? q.wn_radps : Infinity,
      zeta: typeof q.zeta === "number" ? q.zeta : 1,
      tau_s: numOrNull(q.tau_s, `poles[${i}].tau_s`),
      pair: q.pair === true, dominant: String(q.dominant ?? ""), group: String(q.group ?? ""),
      participation: typeof q.participation === "number" ? q.participation : 0,
      z_abs: Math.hypot(z[0], z[1]),
    };
  });
  if (!Array.isArray(d.loops)) throw new Error("loops is not a list");
  const loops = d.loops.map((l, i): Loop => {
    const q = obj(l, `loops[${i}]`);
    const b = obj(q.bode, `loops[${i}].bode`);
    const axis = String(q.axis) as Axis;
    if (!AXES.includes(axis)) throw new Error(`loops[${i}].axis = ${String(q.axis)} is not an axis`);
    return {
      axis,
      gain_margin_db: numOrNull(q.gain_margin_db, "gain_margin_db"),
      gain_margin_w_radps: numOrNull(q.gain_margin_w_radps, "gain_margin_w_radps"),
      phase_margin_deg: numOrNull(q.phase_margin_deg, "phase_margin_deg"),
      crossover_w_radps: numOrNull(q.crossover_w_radps, "crossover_w_radps"),
      delay_margin_s: numOrNull(q.delay_margin_s, "delay_margin_s"),
      disk_alpha: num(q.disk_alpha, "disk_alpha"),
      disk_gain_margin_db: numOrNull(q.disk_gain_margin_db, "disk_gain_margin_db"),
      disk_phase_margin_deg: num(q.disk_phase_margin_deg, "disk_phase_margin_deg"),
      saturated: q.saturated === true,
      bode: { w_radps: nums(b.w_radps, "bode.w_radps"), magnitude_db: nums(b.magnitude_db, "bode.magnitude_db"), phase_deg: nums(b.phase_deg, "bode.phase_deg") },
    };
  });
  const live = d.live === undefined ? null : obj(d.live, "live");
  return {
    controller: String(d.controller), estimates: String(d.estimates ?? "live"),
    kind: String(op.kind), setpoint_deg: nums(op.setpoint_deg, "operating_point.setpoint_deg"),
    notes: Array.isArray(op.notes) ? op.notes.map(String) : [],
    poles, stable: d.stable === true, loops,
    simulated: Array.isArray(d.simulated) ? (d.simulated as Obj[]).map((p) => ({ axis: String(p.axis), frequency_hz: Number(p.frequency_hz), agrees: p.agrees === true, note: String(p.note ?? "") })) : [],
    warnings: Array.isArray(d.warnings) ? d.warnings.map(String) : [],
    live_t_s: live && typeof live.t_s === "number" ? live.t_s : null,
    gains: d.gains && typeof d.gains === "object" ? (d.gains as Record<string, unknown>) : {},
  };
}

export type Level = "ok" | "warn" | "bad";

/**
 * What the banner says: "bad" when a pole is unstable, "warn" when a margin is below
 * 6 dB / 30 deg or the server warns of anything else (a clipped command), "ok" otherwise. The
 * messages are the server's; a finding of the page's own check that the server did not word
 * (an older server) is added in the same terms.
 */
export function verdict(a: Analysis): { level: Level; messages: string[] } {
  const messages = [...a.warnings];
  const unstable = !a.stable || a.poles.some((p) => p.z_abs > 1 + 1e-9);
  if (unstable && !messages.some((m) => /unstable/.test(m))) messages.unshift("a closed-loop pole is unstable (|z| > 1)");
  let low = false;
  for (const l of a.loops) {
    if (l.gain_margin_db !== null && l.gain_margin_db < MIN_GAIN_MARGIN_DB) {
      low = true;
      if (!messages.some((m) => m.startsWith(`${l.axis}: gain margin`))) messages.push(`${l.axis}: gain margin ${l.gain_margin_db.toFixed(2)} dB is below 6 dB`);
    }
    if (l.phase_margin_deg !== null && l.phase_margin_deg < MIN_PHASE_MARGIN_DEG) {
      low = true;
      if (!messages.some((m) => m.startsWith(`${l.axis}: phase margin`))) messages.push(`${l.axis}: phase margin ${l.phase_margin_deg.toFixed(1)} deg is below 30 deg`);
    }
  }
  const level: Level = unstable ? "bad" : low || messages.length ? "warn" : "ok";
  return { level, messages };
}

/**
 * A number for the tables to `digits` significant digits, with its unit ("°" written close).
 * null is the document's "none": `none` says what it means there (∞ for a gain margin, whose
 * phase never crosses −180°; "no ωc" for a phase margin, whose |L| never crosses 1: infinite
 * when |L| stays below 1, undefined when above).
 */
export function fmtInf(x: number | null, digits = 4, unit = "", none = "∞"): string {
  if (x === null) return none;
  if (x === Infinity) return "∞";
  if (x === -Infinity) return "−∞";
  if (!Number.isFinite(x)) return "–";
  const a = Math.abs(x);
  const t = a !== 0 && (a >= 1e5 || a < 1e-3) ? x.toExponential(2) : String(Number(x.toPrecision(digits)));
  return unit ? `${t}${unit.startsWith("°") ? "" : " "}${unit}` : t;
}

/**
 * A pole's s for the table: "−3.5", "−1.2 ± j4.5", "z = 0" (forgotten in one sample); a real
 * negative z (alternating sign each sample) is alone at Im s = π/T_c: "1386 + j3142".
 */
export function fmtPole(p: Pole): string {
  if (p.re === -Infinity) return "z = 0";
  const re = fmtInf(p.re, 4).replace(/^-/, "−");
  if (p.pair) return `${re} ± j${fmtInf(Math.abs(p.im), 4)}`;
  return p.im !== 0 ? `${re} + j${fmtInf(p.im, 4)}` : re;
}

/** τ for the table: null is no decay; an unstable pole grows instead. */
export function fmtTau(p: Pole): string {
  if (p.tau_s !== null) return fmtInf(p.tau_s, 4, "s");
  if (p.re === -Infinity) return "0 s";
  return p.re > 0 ? "grows" : "∞";
}

/** Every pole as a point of the s-plane: a listed pair gives both conjugates; z = 0 has none. */
export function polePoints(poles: Pole[]): { re: number; im: number; group: string; unstable: boolean }[] {
  const out: { re: number; im: number; group: string; unstable: boolean }[] = [];
  for (const p of poles) {
    if (!Number.isFinite(p.re)) continue;
    const unstable = p.z_abs > 1 + 1e-9;
    out.push({ re: p.re, im: p.im, group: p.group, unstable });
    if (p.pair) out.push({ re: p.re, im: -p.im, group: p.group, unstable });
  }
  return out;
}

/**
 * The pole map's scale on both axes: sign(x) log10(1 + |x|), linear near 0 and logarithmic
 * beyond, so that an integrator at −0.1 1/s and a rate pole at −1000 1/s both show, and the
 * sign (which half-plane) is kept.
 */
export function symlog(x: number): number {
  return Math.sign(x) * Math.log10(1 + Math.abs(x));
}
