import { describe, expect, it } from "vitest";
import { analysisQuery, fmtInf, fmtPole, fmtTau, parseAnalysis, polePoints, symlog, verdict } from "../src/analysis";

// A loop as GET /api/analysis writes it (numbers from paper-table4's PID at level): null is
// "none", infinite for a margin.
function loop(axis: string, over: Record<string, unknown> = {}) {
  return {
    axis, saturated: false, gain_margin_db: null, gain_margin_w_radps: null, gain_margin_low_db: null, gain_margin_low_w_radps: null,
    phase_margin_deg: 85.27, crossover_w_radps: 35.13, delay_margin_s: 0.04236, disk_alpha: 1.784, disk_w_radps: 11.6,
    disk_gain_margin_db: 24.87, disk_phase_margin_deg: 83.47,
    bode: { w_radps: [0.001, 1, 3000], magnitude_db: [120, 40, null], phase_deg: [-180, -120, -260] },
    ...over,
  };
}

function doc(over: Record<string, unknown> = {}) {
  return {
    controller: "pid", estimates: "live",
    operating_point: { kind: "trim", setpoint_deg: [0, 0, 0], notes: ["contacts off"] },
    poles: [
      { z: [0.99988, 0], s: [-0.1148, 0], wn_radps: 0.1148, zeta: 1, tau_s: 8.71, pair: false, dominant: "yaw integrator", group: "yaw", participation: 0.97 },
      { z: [0.99, 0.004], s: [-1.2, 4.5], wn_radps: 4.66, zeta: 0.26, tau_s: 0.833, pair: true, dominant: "roll angle", group: "roll", participation: 0.8 },
      { z: [0, 0], s: null, wn_radps: null, zeta: 1, tau_s: null, pair: false, dominant: "thrust", group: "thrusters", participation: 1 },
    ],
    stable: true, neutral_poles: 0,
    loops: [loop("roll"), loop("pitch"), loop("yaw")],
    simulated: [], warnings: [],
    gains: { kp: [60, 60, 45] }, live: { t_s: 12.5, controller: "pid" },
    ...over,
  };
}

describe("analysisQuery", () => {
  it("leaves the defaults out (the live controller at the live state, Θ̂ live, no engine check)", () => {
    expect(analysisQuery({ controller: "live", theta: "live", at: "live", sim: false })).toBe("/api/analysis");
  });
  it("names what was chosen", () => {
    expect(analysisQuery({ controller: "adaptive", theta: "frozen", at: "trim", sim: true })).toBe("/api/analysis?controller=adaptive&theta=frozen&at=trim&sim=1");
  });
});

describe("parseAnalysis", () => {
  it("reads nulls as none: infinite margins, z = 0 as s = −∞, no τ", () => {
    const a = parseAnalysis(doc());
    expect(a.loops.map((l) => l.axis)).toEqual(["roll", "pitch", "yaw"]);
    expect(a.loops[0].gain_margin_db).toBeNull();
    expect(a.loops[0].bode.magnitude_db[2]).toBeNaN(); // |L| infinite there: not drawn
    expect(a.poles[2].re).toBe(-Infinity);
    expect(a.poles[2].tau_s).toBeNull();
    expect(a.poles[1].z_abs).toBeCloseTo(0.99001, 5);
    expect(a.live_t_s).toBe(12.5);
    expect(a.kind).toBe("trim");
  });
  it("names what is missing or of the wrong type", () => {
    expect(() => parseAnalysis(null)).toThrow(/the analysis is not an object/);
    expect(() => parseAnalysis(doc({ poles: undefined }))).toThrow(/poles is not a list/);
    expect(() => parseAnalysis(doc({ loops: [loop("surge")] }))).toThrow(/loops\[0\]\.axis = surge/);
    expect(() => parseAnalysis(doc({ loops: [loop("roll", { phase_margin_deg: "85" })] }))).toThrow(/phase_margin_deg is not a number/);
  });
});

describe("verdict", () => {
  it("is ok for a stable loop with its margins", () => {
    expect(verdict(parseAnalysis(doc()))).toEqual({ level: "ok", messages: [] });
  });
  it("is bad for an unstable pole, with the server's words", () => {
    const w = "unstable pole at s = 1386 1/s (roll rate)";
    const v = verdict(parseAnalysis(doc({ stable: false, warnings: [w] })));
    expect(v).toEqual({ level: "bad", messages: [w] });
  });
  it("is bad for a pole outside the unit circle even when the server did not say so", () => {
    const d = doc();
    d.poles[0].z = [1.2, 0];
    const v = verdict(parseAnalysis(d));
    expect(v.level).toBe("bad");
    expect(v.messages[0]).toMatch(/unstable/);
  });
  it("warns below 6 dB of gain margin or 30 deg of phase margin, at the thresholds' edge too", () => {
    const low = verdict(parseAnalysis(doc({ loops: [loop("roll", { gain_margin_db: 4.2 }), loop("pitch", { phase_margin_deg: 29.9 }), loop("yaw", { gain_margin_db: 6, phase_margin_deg: 30 })] })));
    expect(low.level).toBe("warn");
    expect(low.messages).toEqual(["roll: gain margin 4.20 dB is below 6 dB", "pitch: phase margin 29.9 deg is below 30 deg"]);
    // The server's message is not repeated.
    const worded = verdict(parseAnalysis(doc({ warnings: ["roll: gain margin 4.20 dB is below 6 dB"], loops: [loop("roll", { gain_margin_db: 4.2 })] })));
    expect(worded.messages).toEqual(["roll: gain margin 4.20 dB is below 6 dB"]);
  });
  it("warns for any other warning of the server (a clipped command)", () => {
    const v = verdict(parseAnalysis(doc({ warnings: ["pitch: the torque command is clipped at the operating point (its loop gain is 0 here)"] })));
    expect(v.level).toBe("warn");
  });
});

describe("formatting", () => {
  it("shows none as ∞ or as told, and numbers to 4 significant digits with their unit", () => {
    expect(fmtInf(null)).toBe("∞");
    expect(fmtInf(null, 4, "dB")).toBe("∞");
    expect(fmtInf(null, 4, "°", "no ωc")).toBe("no ωc");
    expect(fmtInf(85.26548, 4, "°")).toBe("85.27°");
    expect(fmtInf(24.87, 3, "dB")).toBe("24.9 dB");
    expect(fmtInf(0.042357, 3, "s")).toBe("0.0424 s");
    expect(fmtInf(-Infinity)).toBe("−∞");
    expect(fmtInf(NaN)).toBe("–");
    expect(fmtInf(1.5e-7)).toBe("1.50e-7");
  });
  it("writes a pair once with ±j, z = 0 apart, and τ of a growing pole as such", () => {
    const a = parseAnalysis(doc());
    expect(fmtPole(a.poles[0])).toBe("−0.1148");
    expect(fmtPole(a.poles[1])).toBe("−1.2 ± j4.5");
    expect(fmtPole(a.poles[2])).toBe("z = 0");
    expect(fmtPole({ ...a.poles[0], re: 1386, im: 3141.59 })).toBe("1386 + j3142"); // z < −1
    expect(fmtTau(a.poles[0])).toBe("8.71 s");
    expect(fmtTau(a.poles[2])).toBe("0 s");
    expect(fmtTau({ ...a.poles[0], re: 1386, tau_s: null })).toBe("grows");
  });
});

describe("pole map", () => {
  it("draws both conjugates of a pair, skips z = 0, marks poles outside the unit circle", () => {
    const d = doc();
    d.poles[0].z = [1.2, 0];
    const pts = polePoints(parseAnalysis(d).poles);
    expect(pts.map((p) => [p.re, p.im])).toEqual([[-0.1148, 0], [-1.2, 4.5], [-1.2, -4.5]]);
    expect(pts.map((p) => p.unstable)).toEqual([true, false, false]);
  });
  it("scales by sign(x) log10(1 + |x|): odd, 0 at 0, increasing", () => {
    expect(symlog(0)).toBe(0);
    expect(symlog(9)).toBeCloseTo(1, 12);
    expect(symlog(-999)).toBeCloseTo(-3, 12);
    const xs = [-1386, -33, -0.1148, 0, 0.5, 33];
    expect(xs.map(symlog)).toEqual([...xs.map(symlog)].sort((a, b) => a - b));
  });
});
