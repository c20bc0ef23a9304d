import { describe, expect, it } from "vitest";
import { buildSpec, formFieldOf, gainsOfParameters, tuneFromEvent } from "../src/tune";

const kp = { key: "kp", min: 1, max: 2000, perAxis: false, log: true };
const kd = { key: "kd", min: 1, max: 500, perAxis: true, log: false };

describe("buildSpec", () => {
  it("makes a tune spec of the form: paths under the controller, the preset's terms, the budget", () => {
    const s = buildSpec({ controller: "pid", gains: [kp, kd], scenarios: ["paper-table4"], objective: "settling", budget: 20, seed: 3, duration_s: 10 });
    expect(s).toEqual({
      name: "dashboard-pid", controller: "pid",
      parameters: [
        { path: "controllers.pid.kp", min: 1, max: 2000, log: true, per_axis: false },
        { path: "controllers.pid.kd", min: 1, max: 500, log: false, per_axis: true },
      ],
      scenarios: ["paper-table4"],
      objective: [{ metric: "steps.settling_2pct_s", reduce: "mean", penalty: 5 }],
      optimizer: { budget: 20, seed: 3 },
      set: { "scenario.duration": 10 },
    });
  });
  it("cuts the schedule it is given at the duration (a schedule may not outlast its scenario)", () => {
    const schedule = [{ t: 0 }, { t: 5 }, { t: 10 }, { t: 15 }];
    const s = buildSpec({ controller: "pid", gains: [kp], scenarios: ["x"], objective: "iae", budget: 8, seed: 1, duration_s: 10, schedule });
    expect(s.set).toEqual({ "scenario.duration": 10, "scenario.schedule": [{ t: 0 }, { t: 5 }] });
  });
  it("picks a local method that takes one coordinate when there is one", () => {
    const one = buildSpec({ controller: "pid", gains: [kp], scenarios: ["x"], objective: "iae", budget: 8, seed: 1, duration_s: null });
    expect(one.optimizer).toEqual({ budget: 8, seed: 1, local: "LN_SBPLX" });
    const three = buildSpec({ controller: "pid", gains: [{ ...kp, perAxis: true }], scenarios: ["x"], objective: "iae", budget: 8, seed: 1, duration_s: null });
    expect(three.optimizer).toEqual({ budget: 8, seed: 1 });
  });
  it("keeps the scenarios' duration when none is given", () => {
    const s = buildSpec({ controller: "adaptive", gains: [{ ...kd, key: "lambda" }], scenarios: ["a", "b"], objective: "iae", budget: 50, seed: 1, duration_s: null });
    expect(s.set).toBeUndefined();
    expect((s.parameters as { path: string }[])[0].path).toBe("controllers.adaptive.lambda");
  });
});

describe("formFieldOf", () => {
  it("maps the server's spec field to the form's", () => {
    expect(formFieldOf("spec.parameters[1].min", [kp, kd])).toBe("kd.min");
    expect(formFieldOf("spec.parameters[0]", [kp, kd])).toBe("kp");
    expect(formFieldOf("spec.optimizer.budget", [kp])).toBe("budget");
    expect(formFieldOf("spec.scenarios[0]", [kp])).toBe("scenarios");
    expect(formFieldOf("spec.parameters[7].max", [kp])).toBeNull();
    expect(formFieldOf(null, [kp])).toBeNull();
  });
});

describe("gainsOfParameters", () => {
  it("takes the controller's gains by key and lists the rest", () => {
    expect(gainsOfParameters("pid", { "controllers.pid.kp": [1, 2, 3], "controllers.pid.kd": 4, "scenario.duration": 5, "controllers.adaptive.kd": [1, 1, 1] }))
      .toEqual({ gains: { kp: [1, 2, 3], kd: 4 }, other: ["scenario.duration", "controllers.adaptive.kd"] });
  });
});

describe("tuneFromEvent", () => {
  it("takes the event's fields; best stays null until there is one", () => {
    expect(tuneFromEvent({ event: "tune", id: "t1", status: "running", done: 3, total: 20, best: null, evals_per_s: 2, eta_s: 8 }))
      .toEqual({ id: "t1", status: "running", done: 3, total: 20, best: null, evals_per_s: 2, eta_s: 8 });
    expect(tuneFromEvent({ event: "tune", id: "t1", status: "done", best: 0.25 })?.best).toBe(0.25);
    expect(tuneFromEvent({ event: "tune", status: "done" })).toBeNull();
  });
});
