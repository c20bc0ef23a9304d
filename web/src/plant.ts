// The plant beyond the paper (shared/PLANT.md) as the dashboard edits it: the shape of
// `config.plant`, the server's ranges for every number (io/config_json.cpp) with its messages,
// which parts are on, and what the thruster layout can reach. No DOM here.

import { checkNumber, fmtNum, type FieldError } from "./validate";

export type Vec3 = [number, number, number];

export interface Thruster {
  position_m: Vec3;
  direction: Vec3;
  min_N: number;
  max_N: number;
  time_constant_s: number;
}

export interface Pulse {
  t_start: number;
  t_end: number;
  torque_Nm: Vec3;
}

export interface Wave {
  axis: number; // 0 roll, 1 pitch, 2 yaw
  amplitude_Nm: number;
  frequency_hz: number;
  phase_deg: number;
}

export interface GaussMarkov {
  sigma_mps?: number;
  sigma_Nm?: number;
  tau_s: number;
  seed: number;
}

export interface Plant {
  hydrostatics: { enabled: boolean; buoyancy_N: number; buoyancy_from: "vehicle" | "explicit"; r_B_m: Vec3 };
  added_mass: { enabled: boolean; A1_kg: Vec3; A2_kgm2: Vec3 };
  current: { enabled: boolean; velocity_ned_mps: Vec3; gauss_markov: GaussMarkov };
  disturbance: { bias_Nm: Vec3; pulses: Pulse[]; wave: Wave[]; random: GaussMarkov };
  sensors: {
    enabled: boolean; gyro_sigma_radps: number; gyro_bias_walk_radps_sqrt_s: number;
    attitude_sigma_rad: number; delay_samples: number; seed: number;
  };
  actuators: {
    model: "torque_box" | "thrusters";
    torque_limit_Nm: number;
    thrusters: Thruster[];
    allocation?: { thrusters: number; rank: number; unreachable: number[][] };
  };
}

export type PartKey = keyof Plant;
export const PART_KEYS: readonly PartKey[] = ["hydrostatics", "added_mass", "current", "disturbance", "sensors", "actuators"];

/** One number (or vector) of a part. `path` is inside the part: "r_B_m", "gauss_markov.tau_s". */
export interface PlantNum {
  path: string;
  label: string;
  parts?: readonly string[]; // a vector: component names
  min: number;
  max: number;
  minOpen?: boolean;
  whole?: boolean;
  unit: string;
  slider: [number, number];
  step: number;
  title?: string;
  unitLabel?: string; // the unit as the label shows it, when shorter than the server's
  rangeText?: string; // the server's own wording of a range fmtNum cannot reproduce (2^53)
}

const XYZ = ["x", "y", "z"] as const;
const NED = ["N", "E", "D"] as const;
const SEED_MAX = 9007199254740992; // 2^53, printed by the server as 9.00719925474e+15
const SEED: Omit<PlantNum, "path" | "label"> = {
  min: 0, max: SEED_MAX, whole: true, unit: "", slider: [0, 100], step: 1, rangeText: "[0, 9.00719925474e+15]",
  title: "seed of the part's own random generator (a whole number)",
};

export interface PartSpec {
  key: PartKey;
  title: string;
  hint: string;
  hasEnabled: boolean;
  nums: readonly PlantNum[];
}

export const PART_SPECS: readonly PartSpec[] = [
  {
    key: "hydrostatics", title: "Hydrostatics", hasEnabled: true,
    hint: "Weight and buoyancy; the centre of buoyancy r_B above the centre of mass gives the pendulum (roll, pitch) restoring moment.",
    nums: [
      { path: "buoyancy_N", label: "B", min: 0, max: 1e7, unit: "N", slider: [100, 220], step: 0.5, title: "buoyancy; equal to the weight while it follows the vehicle" },
      { path: "r_B_m", label: "r_B", parts: XYZ, min: -10, max: 10, unit: "m", slider: [-0.1, 0.1], step: 0.001, title: "centre of buoyancy, body frame (z down: negative is above)" },
    ],
  },
  {
    key: "added_mass", title: "Added mass", hasEnabled: true,
    hint: "Diagonal A₁ (surge, sway, heave) and A₂ (roll, pitch, yaw); the controllers keep their dry inertia.",
    nums: [
      { path: "A1_kg", label: "A₁", parts: ["u", "v", "w"], min: 0, max: 1e5, unit: "kg", slider: [0, 30], step: 0.5 },
      { path: "A2_kgm2", label: "A₂", parts: ["p", "q", "r"], min: 0, max: 1e5, unit: "kg m²", slider: [0, 0.3], step: 0.005 },
    ],
  },
  {
    key: "current", title: "Water current", hasEnabled: true,
    hint: "A current in NED, constant or Gauss-Markov around the mean (σ > 0).",
    nums: [
      { path: "velocity_ned_mps", label: "v_c", parts: NED, min: -10, max: 10, unit: "m/s", slider: [-0.5, 0.5], step: 0.01 },
      { path: "gauss_markov.sigma_mps", label: "σ", min: 0, max: 10, unit: "m/s", slider: [0, 0.2], step: 0.005, title: "stationary σ of the Gauss-Markov part (0: constant)" },
      { path: "gauss_markov.tau_s", label: "T", min: 0, minOpen: true, max: 1e6, unit: "s", slider: [0.5, 60], step: 0.5, title: "correlation time" },
      { path: "gauss_markov.seed", label: "seed", ...SEED },
    ],
  },
  {
    key: "disturbance", title: "Disturbance torque", hasEnabled: false,
    hint: "A body-frame torque: a bias, pulses, waves and a random part, on whenever any is non-zero. Pulse times are simulation time.",
    nums: [
      { path: "bias_Nm", label: "bias", parts: XYZ, min: -1e4, max: 1e4, unit: "N m", slider: [-5, 5], step: 0.1 },
      { path: "random.sigma_Nm", label: "σ", min: 0, max: 1e4, unit: "N m", slider: [0, 5], step: 0.1, title: "stationary σ of the Gauss-Markov torque per axis (0: off)" },
      { path: "random.tau_s", label: "T", min: 0, minOpen: true, max: 1e6, unit: "s", slider: [0.1, 30], step: 0.1, title: "correlation time" },
      { path: "random.seed", label: "seed", ...SEED },
    ],
  },
  {
    key: "sensors", title: "Sensors", hasEnabled: true,
    hint: "The controllers see measurements: gyro noise and bias walk, an AHRS error, a delay in control periods.",
    nums: [
      { path: "gyro_sigma_radps", label: "σ_g", min: 0, max: 10, unit: "rad/s", slider: [0, 0.02], step: 0.0005, title: "gyro white noise per axis per control sample" },
      { path: "gyro_bias_walk_radps_sqrt_s", label: "σ_b", min: 0, max: 10, unit: "rad/s/sqrt(s)", unitLabel: "rad/s/√s", slider: [0, 0.01], step: 0.0001, title: "gyro bias random walk" },
      { path: "attitude_sigma_rad", label: "σ_a", min: 0, max: 1, unit: "rad", slider: [0, 0.02], step: 0.0005, title: "attitude error per axis per control sample (0.1° = 0.001745 rad)" },
      { path: "delay_samples", label: "delay", min: 0, max: 10000, whole: true, unit: "", slider: [0, 20], step: 1, title: "control periods between measuring and seeing (a whole number)" },
      { path: "seed", label: "seed", ...SEED },
    ],
  },
  {
    key: "actuators", title: "Actuators", hasEnabled: false,
    hint: "torque_box: the paper's ideal torque, clipped per axis; thrusters: the layout below, allocated by the pseudo-inverse.",
    nums: [
      { path: "torque_limit_Nm", label: "box limit", min: 0, minOpen: true, max: 1e4, unit: "N m", slider: [1, 100], step: 1, title: "the torque box's limit per axis" },
    ],
  },
];

export const WAVE_AXES = ["roll", "pitch", "yaw"] as const;

/** Columns of the pulse and wave tables, with their ranges. */
export const PULSE_CELLS: readonly (PlantNum & { key: string })[] = [
  { key: "t_start", path: "t_start", label: "t_start", min: 0, max: 1e6, unit: "s", slider: [0, 0], step: 0.1 },
  { key: "t_end", path: "t_end", label: "t_end", min: 0, max: 1e6, unit: "s", slider: [0, 0], step: 0.1 },
  { key: "torque_Nm[0]", path: "torque_Nm[0]", label: "τx", min: -1e4, max: 1e4, unit: "N m", slider: [0, 0], step: 0.1 },
  { key: "torque_Nm[1]", path: "torque_Nm[1]", label: "τy", min: -1e4, max: 1e4, unit: "N m", slider: [0, 0], step: 0.1 },
  { key: "torque_Nm[2]", path: "torque_Nm[2]", label: "τz", min: -1e4, max: 1e4, unit: "N m", slider: [0, 0], step: 0.1 },
];
export const WAVE_CELLS: readonly (PlantNum & { key: string })[] = [
  { key: "amplitude_Nm", path: "amplitude_Nm", label: "amplitude", min: 0, max: 1e4, unit: "N m", slider: [0, 0], step: 0.1 },
  { key: "frequency_hz", path: "frequency_hz", label: "frequency", min: 0, max: 1e3, unit: "Hz", slider: [0, 0], step: 0.01 },
  { key: "phase_deg", path: "phase_deg", label: "phase", min: -360, max: 360, unit: "deg", slider: [0, 0], step: 1 },
];
export const MAX_PULSES = 1000;
export const MAX_WAVES = 100;

/** Reads `path` ("gauss_markov.tau_s", "r_B_m") of a part object. */
export function getPath(obj: unknown, path: string): unknown {
  let o = obj as Record<string, unknown> | undefined;
  for (const k of path.split(".")) o = o?.[k] as Record<string, unknown> | undefined;
  return o;
}

/** Writes `path` of a part object, making the objects on the way. */
export function setPath(obj: Record<string, unknown>, path: string, value: unknown): void {
  const keys = path.split(".");
  let o = obj;
  for (const k of keys.slice(0, -1)) {
    if (typeof o[k] !== "object" || o[k] === null) o[k] = {};
    o = o[k] as Record<string, unknown>;
  }
  o[keys[keys.length - 1]] = value;
}

/** The server's check of one number, with its message. `field` is the full config path. */
export function checkPlantNumber(field: string, x: number, spec: PlantNum, shown?: string): FieldError | null {
  const range = spec.rangeText ?? `${spec.minOpen ? "(" : "["}${fmtNum(spec.min)}, ${fmtNum(spec.max)}]`;
  const valid = spec.unit ? `${range} ${spec.unit}` : range;
  if (!Number.isFinite(x)) return { field, message: `${field} = ${shown ?? String(x)} is not a number; valid: ${valid}` };
  if (spec.whole && !Number.isInteger(x)) {
    return { field, message: `${field} = ${fmtNum(x)} is not a whole number; valid: a whole number in ${valid}` };
  }
  if (spec.rangeText) {
    const low = spec.minOpen ? x <= spec.min : x < spec.min;
    return low || x > spec.max ? { field, message: `${field} = ${fmtNum(x)} is out of range; valid: ${valid}` } : null;
  }
  return checkNumber(field, x, spec, shown);
}

/**
 * Every error in a part as the page sends it ({part: {...}}): the ranges of each number, the
 * pulse and wave rows, and the list lengths. The checks across fields (a pulse ending before
 * it starts, a buoyancy that differs from the weight it should follow) are the server's; its
 * message comes back naming the field and is shown there the same way.
 */
export function validatePart(key: PartKey, part: Record<string, unknown>): FieldError[] {
  const errs: FieldError[] = [];
  const spec = PART_SPECS.find((s) => s.key === key)!;
  const base = `plant.${key}`;
  for (const n of spec.nums) {
    const v = getPath(part, n.path);
    if (v === undefined) continue; // not sent: keeps its value
    if (n.parts) {
      const arr = v as number[];
      arr.forEach((x, i) => {
        const e = checkPlantNumber(`${base}.${n.path}[${i}]`, x, n);
        if (e) errs.push(e);
      });
    } else {
      const e = checkPlantNumber(`${base}.${n.path}`, v as number, n);
      if (e) errs.push(e);
    }
  }
  if (key === "disturbance") {
    const pulses = (part.pulses as Pulse[] | undefined) ?? [];
    const waves = (part.wave as Wave[] | undefined) ?? [];
    if (pulses.length > MAX_PULSES) errs.push({ field: `${base}.pulses`, message: `${base}.pulses has ${pulses.length} pulses; valid: at most ${MAX_PULSES}` });
    if (waves.length > MAX_WAVES) errs.push({ field: `${base}.wave`, message: `${base}.wave has ${waves.length} waves; valid: at most ${MAX_WAVES}` });
    pulses.forEach((p, i) => {
      for (const c of PULSE_CELLS) {
        const x = c.key.startsWith("torque") ? p.torque_Nm[Number(c.key[10])] : (p as unknown as Record<string, number>)[c.key];
        const e = checkPlantNumber(`${base}.pulses[${i}].${c.key}`, x, c);
        if (e) errs.push(e);
      }
    });
    waves.forEach((w, i) => {
      const e = checkPlantNumber(`${base}.wave[${i}].axis`, w.axis, { path: "axis", label: "axis", min: 0, max: 2, whole: true, unit: "", slider: [0, 2], step: 1 });
      if (e) errs.push(e);
      for (const c of WAVE_CELLS) {
        const e2 = checkPlantNumber(`${base}.wave[${i}].${c.key}`, (w as unknown as Record<string, number>)[c.key], c);
        if (e2) errs.push(e2);
      }
    });
  }
  return errs;
}

/** PLANT.md 4: the disturbance is on when any of its terms is (engine's DisturbanceConfig::any). */
export function disturbanceOn(d: Plant["disturbance"] | undefined): boolean {
  if (!d) return false;
  return d.bias_Nm.some((x) => x !== 0) || d.pulses.length > 0 || d.wave.length > 0 || (d.random.sigma_Nm ?? 0) > 0;
}

/** Which parts are on: what the plots and the 3D view draw depends on it. */
export interface PlantShape {
  sensors: boolean;
  thrusters: number; // 0: the torque box
  disturbance: boolean;
  current: boolean;
  key: string;
}

export function plantShape(p: Plant | undefined | null): PlantShape {
  const sensors = !!p?.sensors.enabled;
  const thrusters = p?.actuators.model === "thrusters" ? p.actuators.thrusters.length : 0;
  const disturbance = disturbanceOn(p?.disturbance);
  const current = !!p?.current.enabled;
  return { sensors, thrusters, disturbance, current, key: `${+sensors}${thrusters}${+disturbance}${+current}` };
}

const WRENCH = ["surge force X", "sway force Y", "heave force Z", "roll moment K", "pitch moment M", "yaw moment N"];

/** The allocation report of a layout in words: "rank 5 of 6; cannot produce: roll moment K". */
export function describeAllocation(a: Plant["actuators"]["allocation"] | undefined): string {
  if (!a) return "";
  const parts = (a.unreachable ?? []).map((v) => {
    const big = v.map((x, i) => [Math.abs(x), i] as const).filter(([x]) => x > 1e-6);
    if (big.length === 1) return WRENCH[big[0][1]];
    return `(${v.map((x) => fmtNum(Number(x.toFixed(3)))).join(", ")})`;
  });
  return `rank ${a.rank} of 6 with ${a.thrusters} thrusters` + (parts.length ? `; cannot produce: ${parts.join("; ")}` : "; every direction reachable");
}

/** Distinct thrust limits of a layout, for the plot's guide lines: value and the thrusters at it. */
export function thrustLimits(th: readonly Thruster[]): { y: number; kind: "min" | "max"; which: number[] }[] {
  const out: { y: number; kind: "min" | "max"; which: number[] }[] = [];
  th.forEach((t, i) => {
    for (const [kind, y] of [["max", t.max_N], ["min", t.min_N]] as const) {
      const g = out.find((o) => o.kind === kind && o.y === y);
      if (g) g.which.push(i + 1);
      else out.push({ y, kind, which: [i + 1] });
    }
  });
  return out;
}

/** Colours of the thrusters: the thrust plot, the layout table and the arrows in 3D. */
export const THRUSTER_COLORS = [
  "#d1495b", "#e8a33d", "#2e8b57", "#1f9aa6", "#3b6fd8", "#8e5cc9", "#c2407f", "#6b8e23",
  "#8c564b", "#17becf", "#bcbd22", "#7f7f7f", "#ff7f0e", "#1f77b4", "#9467bd", "#2ca02c",
];

/**
 * The live plant as experiment overrides ({"plant.sensors": {...}, ...}): every part whole, the
 * thruster layout included, without what the server derives (the allocation report) and without
 * a buoyancy that only follows the weight (the experiment's vehicle may differ).
 */
export function livePlantOverrides(p: Plant): Record<string, unknown> {
  const out: Record<string, unknown> = {};
  for (const k of PART_KEYS) {
    const part = structuredClone(p[k]) as unknown as Record<string, unknown>;
    if (k === "actuators") delete part.allocation;
    if (k === "hydrostatics" && part.buoyancy_from === "vehicle") delete part.buoyancy_N;
    out[`plant.${k}`] = part;
  }
  return out;
}
