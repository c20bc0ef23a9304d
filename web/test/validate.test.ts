import { describe, expect, it } from "vitest";
import { parseNumber, TABLE4, validateGains, validateSchedule, validateSetpoint } from "../src/validate";

const pid = { kp: [60, 60, 45], kd: [35, 35, 25], ki: [10, 10, 5], error_frame: "body", inertia_estimate: [0.2568, 0.3841, 0.3716] };
const adaptive = {
  kd: [20, 10, 10], lambda: [25, 20, 20], gamma: [20, 20, 15, 15, 15, 15], theta0: [0, 0, 0, 0, 0, 0],
  theta_max: [1.0272, 1.16, 1.5364, 2.124, 1.4864, 1.38], regressor: "reference",
};

describe("parseNumber", () => {
  it("takes plain and exponent numerals", () => {
    expect(parseNumber(" 60 ")).toBe(60);
    expect(parseNumber("-1.5e-3")).toBe(-0.0015);
    expect(parseNumber(".5")).toBe(0.5);
  });
  it("refuses everything else", () => {
    for (const s of ["", "abc", "1,5", "1e400", "NaN", "Infinity", "0x10", "5 5", "--1"]) expect(parseNumber(s)).toBeNaN();
  });
});

describe("validateGains", () => {
  it("accepts the paper's gains", () => {
    expect(validateGains("pid", pid)).toEqual([]);
    expect(validateGains("adaptive", adaptive)).toEqual([]);
  });
  it("names the field and the range like the server", () => {
    const e = validateGains("pid", { ...pid, kp: [60, 60, -3] });
    expect(e).toEqual([{ field: "gains.kp[2]", message: "kp[2] = -3 is out of range; valid: [0, 100000] 1/s²" }]);
  });
  it("refuses a zero inertia estimate (open interval) and a non-number", () => {
    const e = validateGains("pid", { ...pid, inertia_estimate: [0, 0.3, NaN] });
    expect(e.map((x) => x.field)).toEqual(["gains.inertia_estimate[0]", "gains.inertia_estimate[2]"]);
  });
  it("refuses an unknown error frame", () => {
    expect(validateGains("pid", { ...pid, error_frame: "world" })[0].field).toBe("gains.error_frame");
  });
  it("checks Θ̂(0) against Θ_max", () => {
    const e = validateGains("adaptive", { ...adaptive, theta0: [2, 0, 0, 0, 0, 0] });
    expect(e).toEqual([{ field: "gains.theta0[0]", message: "theta0[0] = 2 is above theta_max; valid: [0, 1.0272]" }]);
  });
  it("needs every component", () => {
    expect(validateGains("adaptive", { ...adaptive, gamma: [1, 2, 3] })[0].field).toBe("gains.gamma");
  });
});

describe("validateSetpoint", () => {
  it("keeps pitch within ±90°", () => {
    expect(validateSetpoint({ theta_deg: 30, u: 0.4 })).toEqual([]);
    expect(validateSetpoint({ theta_deg: 120 })[0]).toEqual({
      field: "theta_deg", message: "theta_deg = 120 is out of range; valid: [-90, 90] deg",
    });
  });
});

describe("validateSchedule", () => {
  const off = { enabled: false, duration: 1 };
  it("accepts Table 4", () => {
    expect(TABLE4).toHaveLength(10);
    expect(TABLE4[1]).toEqual({ t: 5, u: 0.4, phi_deg: 0, theta_deg: -20, psi_deg: 20 });
    expect(validateSchedule([...TABLE4], off)).toEqual([]);
  });
  it("starts at 0 and increases strictly", () => {
    const rows = [...TABLE4].map((r) => ({ ...r }));
    rows[0].t = 1;
    rows[3].t = 10;
    expect(validateSchedule(rows, off).map((e) => e.field)).toEqual(["schedule[0].t", "schedule[3].t"]);
  });
  it("checks each cell's range", () => {
    const rows = [{ t: 0, u: 0.4, phi_deg: 0, theta_deg: 95, psi_deg: 0 }];
    expect(validateSchedule(rows, off)[0].field).toBe("schedule[0].theta_deg");
  });
  it("reports every error at once and quotes what was typed, never NaN (issue 16)", () => {
    const rows = [...TABLE4].map((r) => ({ ...r }));
    rows[1].u = NaN; // typed "abc"
    rows[2].theta_deg = 95;
    rows[4].t = 12; // before row 3 (t = 15)
    const shown = new Map([["schedule[1].u", "abc"]]);
    const errs = validateSchedule(rows, off, shown);
    expect(errs.map((e) => e.field)).toEqual(["schedule[1].u", "schedule[2].theta_deg", "schedule[4].t"]);
    expect(errs[0].message).toBe('schedule[1].u = "abc" is not a number; valid: [-10, 10] m/s');
    expect(errs.some((e) => /NaN/.test(e.message))).toBe(false);
  });
  it("skips the order check next to a cell that is not a number", () => {
    const rows = [...TABLE4].map((r) => ({ ...r }));
    rows[2].t = NaN;
    expect(validateSchedule(rows, off, new Map([["schedule[2].t", "x"]])).map((e) => e.field)).toEqual(["schedule[2].t"]);
  });
  it("needs a row", () => {
    expect(validateSchedule([], off)[0].field).toBe("schedule");
  });
  it("fits the smoothing into every segment but the last", () => {
    expect(validateSchedule([...TABLE4], { enabled: true, duration: 5 })).toEqual([]);
    const e = validateSchedule([...TABLE4], { enabled: true, duration: 6 });
    expect(e[0].field).toBe("smoothing.duration");
    expect(validateSchedule([{ t: 0, u: 0, phi_deg: 0, theta_deg: 0, psi_deg: 0 }], { enabled: true, duration: 100 })).toEqual([]);
    expect(validateSchedule([...TABLE4], { enabled: true, duration: 0 })[0].field).toBe("smoothing.duration");
  });
});
