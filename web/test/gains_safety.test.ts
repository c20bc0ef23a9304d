import { describe, expect, it } from "vitest";
import { attitudeError, paperGains, predictedTorque, quatError, safetyWarnings, saturationWarnings, scaleWarnings, type LiveState } from "../src/gains_safety";
import controllers from "../../config/controllers.json";
import vehicle from "../../config/vehicle.json";

const paper = paperGains(controllers, vehicle);

/** Level, with the desired attitude a yaw of a degrees away (R_d = Rz(a), R = I). */
const yawedBy = (aDeg: number, r = 0): LiveState => ({ q: [1, 0, 0, 0], desiredDeg: [0, 0, aDeg], w_B: [0, 0, r] });

describe("paperGains", () => {
  it("resolves as the server does (GET /api/config of a fresh server)", () => {
    expect(paper.pid.kp).toEqual([60, 60, 45]);
    expect(paper.pid.inertia_estimate).toEqual([0.2568, 0.3841, 0.3716]);
    // The server's resolved theta_max for config/vehicle.json: 4 x (Ixx, a_p, Iyy, a_q, Izz, a_r).
    const server = [1.0272, 1.16, 1.5364, 2.124, 1.4864, 1.38];
    (paper.adaptive.theta_max as number[]).forEach((x, i) => expect(x).toBeCloseTo(server[i], 12));
  });
});

describe("scaleWarnings", () => {
  it("more than 10x either way asks; exactly 10x and a paper value of 0 do not", () => {
    expect(scaleWarnings({ kp: [99999, 60, 45] }, paper.pid)).toEqual(["kp[0] = 99999 is 1670x the paper's 60"]);
    expect(scaleWarnings({ kp: [600, 6, 450] }, paper.pid)).toEqual([]);
    expect(scaleWarnings({ kp: [601, 5, 45] }, paper.pid)).toEqual(["kp[0] = 601 is 10x the paper's 60", "kp[1] = 5 is 1/12 of the paper's 60"]);
    expect(scaleWarnings({ kd: [0, 35, 25] }, paper.pid)).toEqual(["kd[0] = 0 is 0, the paper's 35"]);
    expect(scaleWarnings({ theta0: [5, 5, 5, 5, 5, 5] }, paper.adaptive)).toEqual([]);
  });
});

describe("the torque at the present state", () => {
  it("η_E = vee(E - Eᵀ) is 2 sin(a) about the axis of the error (E = R_dᵀ R)", () => {
    const e = attitudeError(yawedBy(30));
    expect(e[0]).toBeCloseTo(0, 12);
    expect(e[1]).toBeCloseTo(0, 12);
    expect(e[2]).toBeCloseTo(-2 * Math.sin(Math.PI / 6), 12); // R = I, R_d = Rz(30°): E = Rz(-30°)
  });
  it("g̃ is the vector part of q* ⊗ q_d on the shortest rotation", () => {
    expect(quatError(yawedBy(30))[2]).toBeCloseTo(Math.sin(Math.PI / 12), 12);
    expect(quatError(yawedBy(350))[2]).toBeCloseTo(-Math.sin(Math.PI / 36), 12); // -10°, not +350°
  });
  it("PID: Î (-k_p η_E - k_d ω); adaptive: K_D (-ω + Λ g̃)", () => {
    const s = yawedBy(30, 0.5);
    const tp = predictedTorque("pid", paper.pid, s);
    expect(tp[2]).toBeCloseTo(0.3716 * (-45 * -1 - 25 * 0.5), 12);
    const ta = predictedTorque("adaptive", paper.adaptive, s);
    expect(ta[2]).toBeCloseTo(10 * (-0.5 + 20 * Math.sin(Math.PI / 12)), 12);
  });
  it("a saturation on any axis is a warning; the 10x rule and the torque together", () => {
    expect(saturationWarnings([10, -60, 49.9], 50)).toEqual(["τ_y (pitch) would be -60.0 N m on the next step, beyond the ±50 N m limit"]);
    const big = { ...paper.pid, kp: [60, 60, 400] };
    expect(safetyWarnings("pid", big, paper.pid, yawedBy(30), 50)).toEqual(["τ_z (yaw) would be 148.6 N m on the next step, beyond the ±50 N m limit"]);
    expect(safetyWarnings("pid", paper.pid, paper.pid, yawedBy(30), 50)).toEqual([]);
    expect(safetyWarnings("pid", big, paper.pid, null, 50)).toEqual([]);
    // A transient that saturates with the live gains too is not the change's doing.
    const worse = { ...paper.pid, kp: [60, 60, 200] };
    expect(safetyWarnings("pid", worse, paper.pid, yawedBy(30), 50, worse)).toEqual([]);
    expect(safetyWarnings("pid", big, paper.pid, yawedBy(30), 50, worse)).toEqual(["τ_z (yaw) would be 148.6 N m on the next step (the live gains: 74.3 N m), beyond the ±50 N m limit"]);
    expect(saturationWarnings([62, 0, 0], 50, [55, 0, 0])).toEqual([]);
  });
});
