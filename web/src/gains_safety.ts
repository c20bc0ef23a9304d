// Gains safety (issue 16): the paper's gains as a reference, the values far outside their
// scale, and the torque a gain set would ask for at the present state. Pure.

import { quatFromEulerDeg, type Quat, type Vec3 } from "./quat";
import type { Telemetry } from "./telemetry";
import type { ControllerName, Gains } from "./validate";

/** How far from the paper's value (either way) a gain may go before the page asks. */
export const SCALE_FACTOR = 10;

export interface VehicleJson {
  inertia: number[];
  damping_quadratic: number[];
}

export interface ControllersJson {
  torque_limit: number;
  pid: Record<string, unknown>;
  adaptive: Record<string, unknown>;
}

/**
 * The paper's gains, resolved as the server resolves config/controllers.json: the PID's Î is
 * the vehicle's inertia, the adaptive Θ_max 4 x the vehicle's (I, a) in the regressor's order
 * (Ixx, a_p, Iyy, a_q, Izz, a_r) (MODEL.md; README "What it computes").
 */
export function paperGains(c: ControllersJson, v: VehicleJson): Record<ControllerName, Gains> {
  const nums = (x: unknown) => (x as number[]).slice();
  const pid: Gains = { kp: nums(c.pid.kp), kd: nums(c.pid.kd), ki: nums(c.pid.ki), error_frame: String(c.pid.error_frame ?? "body") };
  pid.inertia_estimate = Array.isArray(c.pid.inertia_estimate) ? nums(c.pid.inertia_estimate) : v.inertia.slice();
  const theta: number[] = [];
  for (let i = 0; i < 3; i++) theta.push(4 * v.inertia[i], 4 * v.damping_quadratic[i]);
  const adaptive: Gains = {
    kd: nums(c.adaptive.kd), lambda: nums(c.adaptive.lambda), gamma: nums(c.adaptive.gamma),
    theta0: nums(c.adaptive.theta0), regressor: String(c.adaptive.regressor ?? "reference"),
    theta_max: Array.isArray(c.adaptive.theta_max) ? nums(c.adaptive.theta_max) : theta,
  };
  return { pid, adaptive };
}

/** Gains more than SCALE_FACTOR x above or below the paper's (a paper value of 0 has no scale). */
export function scaleWarnings(g: Gains, paper: Gains): string[] {
  const out: string[] = [];
  for (const [k, v] of Object.entries(g)) {
    const ref = paper[k];
    if (!Array.isArray(v) || !Array.isArray(ref)) continue;
    v.forEach((x, i) => {
      const r = ref[i];
      if (!(r > 0) || !Number.isFinite(x)) return;
      if (x > SCALE_FACTOR * r) out.push(`${k}[${i}] = ${x} is ${Number((x / r).toPrecision(3))}x the paper's ${r}`);
      else if (x < r / SCALE_FACTOR) out.push(`${k}[${i}] = ${x} is ${x === 0 ? "0, the paper's" : `1/${Number((r / x).toPrecision(3))} of the paper's`} ${r}`);
    });
  }
  return out;
}

/** The present state as the stream gives it: attitude quaternion, desired Euler angles in deg, body rates in rad/s. */
export interface LiveState {
  q: Quat; // body to NED
  desiredDeg: Vec3; // φ_d, θ_d, ψ_d
  w_B: Vec3; // p, q, r
}

/** The latest streamed sample as a LiveState; null before the first or without a quaternion. */
export function liveState(tm: Telemetry): LiveState | null {
  const r = tm.ring;
  const i = r.length - 1;
  if (i < 0) return null;
  const v = (c: "qw" | "qx" | "qy" | "qz" | "phi_d" | "theta_d" | "psi_d" | "p" | "q" | "r") => r.valueAt(tm.col(c), i);
  const q: Quat = [v("qw"), v("qx"), v("qy"), v("qz")];
  if (!q.every(Number.isFinite)) return null;
  return { q, desiredDeg: [v("phi_d"), v("theta_d"), v("psi_d")], w_B: [v("p"), v("q"), v("r")] };
}

type Mat3 = number[][];

function matOfQuat(q: Quat): Mat3 {
  const n = Math.hypot(...q);
  const [w, x, y, z] = q.map((c) => c / n);
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ];
}

/** E = R_dᵀ R and η_E = vee(E - Eᵀ) ((33), (34) body frame): the PID's attitude error. */
export function attitudeError(s: LiveState): Vec3 {
  const R = matOfQuat(s.q);
  const Rd = matOfQuat(quatFromEulerDeg(...s.desiredDeg));
  const E = [0, 1, 2].map((i) => [0, 1, 2].map((j) => Rd[0][i] * R[0][j] + Rd[1][i] * R[1][j] + Rd[2][i] * R[2][j]));
  return [E[2][1] - E[1][2], E[0][2] - E[2][0], E[1][0] - E[0][1]];
}

/** The adaptive controller's g̃ (8): the vector part of q* ⊗ q_d, on the shortest rotation. */
export function quatError(s: LiveState): Vec3 {
  const n = Math.hypot(...s.q);
  const [w1, x1, y1, z1] = [s.q[0] / n, -s.q[1] / n, -s.q[2] / n, -s.q[3] / n]; // q*
  const [w2, x2, y2, z2] = quatFromEulerDeg(...s.desiredDeg);
  const w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2;
  const v: Vec3 = [w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2];
  return w < 0 ? [-v[0], -v[1], -v[2]] : v;
}

/**
 * The torque the gain set would ask for at this state, before saturation, from the terms the
 * page can evaluate. PID: Î (-k_p∘η_E - k_d∘Ω_e) ((37), τ2 = Î T^u) with ω_d = 0 (raw steps)
 * and without the integral, whose state the stream does not carry. Adaptive: K_D∘S with
 * S = -ω + Λ∘g̃ ((10), (12), ω_d = 0) without Φ Θ̂, as Θ̂ is not streamed either. The check is
 * for a new gain, whose proportional and rate terms act on the very next step.
 */
export function predictedTorque(controller: ControllerName, g: Gains, s: LiveState): Vec3 {
  const w = s.w_B;
  const v = (k: string) => (Array.isArray(g[k]) ? (g[k] as number[]) : [0, 0, 0]);
  if (controller === "pid") {
    const e = attitudeError(s);
    const kp = v("kp"), kd = v("kd"), I = v("inertia_estimate");
    return [0, 1, 2].map((i) => I[i] * (-kp[i] * e[i] - kd[i] * w[i])) as Vec3;
  }
  const ge = quatError(s);
  const kd = v("kd"), lam = v("lambda");
  return [0, 1, 2].map((i) => kd[i] * (-w[i] + lam[i] * ge[i])) as Vec3;
}

/** How much more than the live gains' torque the new gains may ask for, beyond the limit, unasked. */
export const SATURATION_MARGIN = 1.25;

/**
 * A line per axis where the new gains' torque passes the limit and is over SATURATION_MARGIN x
 * what the live gains ask for now: a step transient saturates with the paper's gains too
 * (69 N m on Table 4's first step), so only a saturation the change brings on is worth a question.
 */
export function saturationWarnings(tau: Vec3, limitNm: number, tauLive?: Vec3): string[] {
  const axes = ["x (roll)", "y (pitch)", "z (yaw)"];
  return tau.flatMap((t, i) => {
    const now = tauLive ? Math.abs(tauLive[i]) : 0;
    if (!(Math.abs(t) > limitNm && Math.abs(t) > SATURATION_MARGIN * now)) return [];
    const was = tauLive ? ` (the live gains: ${tauLive[i].toFixed(1)} N m)` : "";
    return [`τ_${axes[i]} would be ${t.toFixed(1)} N m on the next step${was}, beyond the ±${limitNm} N m limit`];
  });
}

/** Every reason to ask before sending; empty when none. `live`: the gains running now. */
export function safetyWarnings(controller: ControllerName, g: Gains, paper: Gains, state: LiveState | null, limitNm: number, live?: Gains): string[] {
  const out = scaleWarnings(g, paper);
  if (state) out.push(...saturationWarnings(predictedTorque(controller, g, state), limitNm, live && predictedTorque(controller, live, state)));
  return out;
}
