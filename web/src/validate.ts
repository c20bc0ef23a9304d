// Checks made before anything is sent, with the server's own ranges (io/config_json.cpp)
// and messages in its form ("kp[2] = -3 is out of range; valid: [0, 100000] 1/s^2"), so that a
// typo is caught at the field. The server checks again; a refusal it sends is shown the same way.

export interface FieldError {
  field: string; // the server's config path: "gains.kp[2]", "schedule[1].t", "theta_deg"
  message: string;
}

export interface NumSpec {
  min: number;
  max: number;
  minOpen?: boolean; // (min, max]
  unit: string;
  slider: [number, number]; // the slider's range; the number field takes all of [min, max]
  step: number;
}

export interface VecSpec extends NumSpec {
  key: string;
  label: string; // as in MODEL.md
  n: number;
  parts: readonly string[]; // component names
}

export interface ChoiceSpec {
  key: string;
  label: string;
  choices: readonly string[];
}

const AXES = ["φ", "θ", "ψ"] as const;
const THETA = ["Ixx", "a_p", "Iyy", "a_q", "Izz", "a_r"] as const;

export const PID_GAINS: readonly VecSpec[] = [
  { key: "kp", label: "k_p", n: 3, parts: AXES, min: 0, max: 1e5, unit: "1/s²", slider: [0, 200], step: 0.5 },
  { key: "kd", label: "k_d", n: 3, parts: AXES, min: 0, max: 1e5, unit: "1/s", slider: [0, 100], step: 0.5 },
  { key: "ki", label: "k_i", n: 3, parts: AXES, min: 0, max: 1e5, unit: "1/s³", slider: [0, 50], step: 0.1 },
  {
    key: "inertia_estimate", label: "Î", n: 3, parts: ["xx", "yy", "zz"], min: 0, minOpen: true, max: 1e4,
    unit: "kg m²", slider: [0.01, 1.5], step: 0.001,
  },
];
export const PID_CHOICES: readonly ChoiceSpec[] = [{ key: "error_frame", label: "error frame", choices: ["body", "ned"] }];

export const ADAPTIVE_GAINS: readonly VecSpec[] = [
  { key: "kd", label: "K_D", n: 3, parts: AXES, min: 0, max: 1e5, unit: "N m s", slider: [0, 60], step: 0.5 },
  { key: "lambda", label: "Λ", n: 3, parts: AXES, min: 0, max: 1e4, unit: "1/s", slider: [0, 60], step: 0.5 },
  { key: "gamma", label: "Γ", n: 6, parts: THETA, min: 0, max: 1e6, unit: "", slider: [0, 100], step: 0.5 },
  {
    key: "theta_max", label: "Θ_max", n: 6, parts: THETA, min: 0, minOpen: true, max: 1e4,
    unit: "kg m², N m s²", slider: [0.01, 5], step: 0.01,
  },
  { key: "theta0", label: "Θ̂(0)", n: 6, parts: THETA, min: 0, max: 1e4, unit: "kg m², N m s²", slider: [0, 5], step: 0.01 },
];
export const ADAPTIVE_CHOICES: readonly ChoiceSpec[] = [
  { key: "regressor", label: "regressor", choices: ["reference", "desired"] },
];

export type ControllerName = "pid" | "adaptive";
export const GAIN_SPECS: Record<ControllerName, { vecs: readonly VecSpec[]; choices: readonly ChoiceSpec[] }> = {
  pid: { vecs: PID_GAINS, choices: PID_CHOICES },
  adaptive: { vecs: ADAPTIVE_GAINS, choices: ADAPTIVE_CHOICES },
};

/** A number as typed: finite decimal or exponent notation, nothing else ("", "1,5", "abc" → NaN). */
export function parseNumber(text: string): number {
  const s = text.trim();
  if (!/^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(s)) return NaN;
  const x = Number(s);
  return Number.isFinite(x) ? x : NaN;
}

export function fmtNum(x: number): string {
  if (!Number.isFinite(x)) return String(x);
  return Number(x.toPrecision(6)).toString();
}

function describe(spec: Pick<NumSpec, "min" | "max" | "minOpen" | "unit">): string {
  const range = `${spec.minOpen ? "(" : "["}${fmtNum(spec.min)}, ${fmtNum(spec.max)}]`;
  return spec.unit ? `${range} ${spec.unit}` : range;
}

/** An error for one number, or null when it is inside its range. */
export function checkNumber(field: string, x: number, spec: Pick<NumSpec, "min" | "max" | "minOpen" | "unit">, shown?: string): FieldError | null {
  const name = field.replace(/^gains\./, "");
  if (!Number.isFinite(x)) {
    return { field, message: `${name} = ${shown ?? String(x)} is not a number; valid: ${describe(spec)}` };
  }
  const low = spec.minOpen ? x <= spec.min : x < spec.min;
  if (low || x > spec.max) {
    return { field, message: `${name} = ${fmtNum(x)} is out of range; valid: ${describe(spec)}` };
  }
  return null;
}

export type Gains = Record<string, number[] | string>;

/** Every error in one controller's complete gains document. */
export function validateGains(controller: ControllerName, gains: Gains): FieldError[] {
  const errs: FieldError[] = [];
  const spec = GAIN_SPECS[controller];
  for (const v of spec.vecs) {
    const arr = gains[v.key];
    if (!Array.isArray(arr) || arr.length !== v.n) {
      errs.push({ field: `gains.${v.key}`, message: `${v.key} needs ${v.n} numbers` });
      continue;
    }
    arr.forEach((x, i) => {
      const e = checkNumber(`gains.${v.key}[${i}]`, x, v);
      if (e) errs.push(e);
    });
  }
  for (const c of spec.choices) {
    const val = gains[c.key];
    if (typeof val !== "string" || !c.choices.includes(val)) {
      errs.push({ field: `gains.${c.key}`, message: `${c.key} = ${String(val)} is not one of ${c.choices.join(", ")}` });
    }
  }
  if (controller === "adaptive" && errs.length === 0) {
    const t0 = gains.theta0 as number[];
    const tm = gains.theta_max as number[];
    t0.forEach((x, i) => {
      if (x > tm[i]) {
        errs.push({
          field: `gains.theta0[${i}]`,
          message: `theta0[${i}] = ${fmtNum(x)} is above theta_max; valid: [0, ${fmtNum(tm[i])}]`,
        });
      }
    });
  }
  return errs;
}

export const SETPOINT_SPECS: Record<"phi_deg" | "theta_deg" | "psi_deg" | "u", NumSpec & { label: string }> = {
  phi_deg: { label: "φ", min: -180, max: 180, unit: "deg", slider: [-180, 180], step: 1 },
  theta_deg: { label: "θ", min: -90, max: 90, unit: "deg", slider: [-90, 90], step: 1 },
  psi_deg: { label: "ψ", min: -180, max: 180, unit: "deg", slider: [-180, 180], step: 1 },
  u: { label: "u", min: -10, max: 10, unit: "m/s", slider: [-1, 2], step: 0.05 },
};
export type SetpointKey = keyof typeof SETPOINT_SPECS;

export function validateSetpoint(sp: Partial<Record<SetpointKey, number>>): FieldError[] {
  const errs: FieldError[] = [];
  for (const [k, v] of Object.entries(sp) as [SetpointKey, number][]) {
    const e = checkNumber(k, v, SETPOINT_SPECS[k]);
    if (e) errs.push(e);
  }
  return errs;
}

export interface ScheduleRow {
  t: number;
  u: number;
  phi_deg: number;
  theta_deg: number;
  psi_deg: number;
}
export interface Smoothing {
  enabled: boolean;
  duration: number;
}

const ROW_SPECS: Record<keyof ScheduleRow, Pick<NumSpec, "min" | "max" | "unit">> = {
  t: { min: 0, max: 1e6, unit: "s" },
  u: { min: -10, max: 10, unit: "m/s" },
  phi_deg: { min: -180, max: 180, unit: "deg" },
  theta_deg: { min: -90, max: 90, unit: "deg" },
  psi_deg: { min: -180, max: 180, unit: "deg" },
};
export const ROW_KEYS = Object.keys(ROW_SPECS) as (keyof ScheduleRow)[];

/** The checks of validate_schedule (config_json.cpp): ranges, t from 0 strictly increasing, smoothing. */
export function validateSchedule(rows: ScheduleRow[], smoothing: Smoothing, shown?: ReadonlyMap<string, string>): FieldError[] {
  const errs: FieldError[] = [];
  if (rows.length === 0) return [{ field: "schedule", message: "the schedule needs at least one row" }];
  if (rows.length > 10000) return [{ field: "schedule", message: `${rows.length} rows; valid: at most 10000` }];
  // Every error at once, each quoting what was typed ("abc", not NaN): the range of every cell,
  // then the order of the start times wherever both neighbours are numbers.
  rows.forEach((r, i) => {
    for (const k of ROW_KEYS) {
      const field = `schedule[${i}].${k}`;
      const e = checkNumber(field, r[k], ROW_SPECS[k], shown?.has(field) ? `"${shown.get(field)}"` : undefined);
      if (e) errs.push(e);
    }
  });
  if (Number.isFinite(rows[0].t) && rows[0].t !== 0) {
    errs.push({ field: "schedule[0].t", message: `schedule[0].t = ${fmtNum(rows[0].t)} must be 0; valid: the first row starts at 0 s` });
  }
  for (let i = 1; i < rows.length; i++) {
    if (!Number.isFinite(rows[i].t) || !Number.isFinite(rows[i - 1].t)) continue;
    if (!(rows[i].t > rows[i - 1].t)) {
      errs.push({
        field: `schedule[${i}].t`,
        message: `schedule[${i}].t = ${fmtNum(rows[i].t)} is not after the previous row (${fmtNum(rows[i - 1].t)} s); valid: strictly increasing start times`,
      });
    }
  }
  if (smoothing.enabled) {
    const e = checkNumber("smoothing.duration", smoothing.duration, { min: 0, minOpen: true, max: 1e3, unit: "s" },
      shown?.has("smoothing.duration") ? `"${shown.get("smoothing.duration")}"` : undefined);
    // (Segment lengths mean something once the start times are numbers in order; other cells' errors do not matter to it.)
    const timesOk = rows.every((r, i) => Number.isFinite(r.t) && (i === 0 || r.t > rows[i - 1].t));
    if (e) errs.push(e);
    else if (timesOk) {
      // The live schedule's last row lasts for ever; every other one must fit the move.
      for (let i = 0; i + 1 < rows.length; i++) {
        const len = rows[i + 1].t - rows[i].t;
        if (smoothing.duration > len + 1e-9) {
          errs.push({
            field: "smoothing.duration",
            message: `smoothing.duration = ${fmtNum(smoothing.duration)} is longer than segment ${i}; valid: (0, ${fmtNum(len)}] s`,
          });
          break;
        }
      }
    }
  }
  return errs;
}

/** Table 4 of the paper (config/scenarios/paper-table4.json): a step every 5 s at 0.4 m/s. */
export const TABLE4: readonly ScheduleRow[] = [
  [0, 0, 0], [5, -20, 20], [10, -40, 30], [15, -10, 10], [20, 10, -5],
  [25, 45, -20], [30, 60, -35], [35, 50, -25], [40, 35, -15], [45, 20, 0],
].map(([t, th, ps]) => ({ t, u: 0.4, phi_deg: 0, theta_deg: th, psi_deg: ps }));
