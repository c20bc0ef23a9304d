import { describe, expect, it } from "vitest";
import { rowExperiment, rowGains, specFromForm, specRuns, summaryColumns, validateForm, type ResultLine, type SweepForm, type SweepSpec } from "../src/sweep_spec";
import grid from "../../config/sweeps/pid-gain-grid.json";
import montecarlo from "../../config/sweeps/model-error-montecarlo.json";

const form = (o: Partial<SweepForm> = {}): SweepForm => ({
  name: "page-sweep", scenario: "paper-table4", controller: "pid",
  params: [{ gain: "kp", axis: "all", from: 40, to: 160, count: 3, scale: "log" }], ...o,
});

const live = { kp: [60, 60, 45], kd: [35, 35, 25], ki: [10, 10, 5], error_frame: "body", inertia_estimate: [0.2568, 0.3841, 0.3716] };

describe("the form", () => {
  it("a valid form makes the spec of config/sweeps/README.md", () => {
    expect(validateForm(form())).toEqual([]);
    const s = specFromForm(form({ params: [{ gain: "kd", axis: 1, from: 5, to: 80, count: 16, scale: "linear" }] }));
    expect(s.parameters).toEqual([{ path: "controllers.pid.kd[1]", range: { from: 5, to: 80, count: 16, scale: "linear" } }]);
    expect(s.rank_by).toEqual(grid.rank_by);
    expect(specRuns(s)).toBe(16);
  });
  it("every bad field is named with its valid range", () => {
    const errs = validateForm(form({
      name: "a b",
      params: [
        { gain: "kp", axis: "all", from: 0, to: 2e5, count: 3, scale: "log" },
        { gain: "lambda", axis: 0, from: 1, to: 2, count: 0, scale: "linear" },
        { gain: "kd", axis: 3, from: NaN, to: 2, count: 2.5, scale: "linear" },
      ],
    }));
    expect(errs.map((e) => e.field)).toEqual(["name", "params[0].from", "params[0].to", "params[1].gain", "params[2].axis", "params[2].from", "params[2].count"]);
    expect(errs[1].message).toBe("params[0].from = 0 is out of range; valid: (0, 100000] (log scale)");
    expect(errs[3].message).toMatch(/^params\[1\]\.gain = lambda is not a pid gain; valid: kp, kd, ki, inertia_estimate$/);
    expect(errs[5].message).toBe("params[2].from = not a number is out of range; valid: [0, 100000] 1/s");
    expect(validateForm(form({ params: [] }))[0].field).toBe("params");
    const many = [0, 1, 2].map(() => ({ gain: "kp", axis: "all" as const, from: 1, to: 2, count: 30, scale: "linear" as const }));
    expect(validateForm(form({ params: many }))[0].message).toBe("27000 runs is too many for the form; valid: at most 10000 (upload a spec for more)");
  });
});

describe("the shipped specs' run counts (config/sweeps/README.md)", () => {
  it("pid-gain-grid: 11 x 16 x 5 = 880 runs; the Monte-Carlo: 200 draws per controller", () => {
    expect(specRuns(grid as SweepSpec)).toBe(880);
    expect(specRuns(montecarlo as SweepSpec)).toBe(400);
  });
});

describe("a best run back into gains and an experiment", () => {
  const spec = grid as SweepSpec;
  const row: ResultLine = { index: 7, status: "ok", parameters: { "controllers.pid.kp": 452.5, "controllers.pid.kd": 80, "controllers.pid.ki": 10 }, metrics: {} };
  it("a number on a three-axis gain sets all three; the other gains stay the live ones", () => {
    const g = rowGains(spec, row, live);
    expect(g.controller).toBe("pid");
    expect(g.gains.kp).toEqual([452.5, 452.5, 452.5]);
    expect(g.gains.ki).toEqual([10, 10, 10]);
    expect(g.gains.inertia_estimate).toEqual(live.inertia_estimate);
    expect(g.changed).toEqual(["controllers.pid.kp", "controllers.pid.kd", "controllers.pid.ki"]);
    expect(live.kp).toEqual([60, 60, 45]); // not modified
  });
  it("one axis (kd[1]), a named parameter, a controller parameter, a path that is not a gain", () => {
    const s: SweepSpec = {
      scenario: "paper-table4", set: { "physics.dt": 0.0005 },
      parameters: [{ path: "controller", values: ["pid", "adaptive"] }, { name: "damp", path: "controllers.adaptive.kd[1]", values: [5, 9] }, { path: "vehicle.mass", values: [15, 17] }],
    };
    const r: ResultLine = { index: 3, status: "ok", parameters: { controller: "adaptive", damp: 9, "vehicle.mass": 17 }, metrics: {} };
    const g = rowGains(s, r, { kd: [20, 10, 10], lambda: [25, 20, 20] });
    expect(g.controller).toBe("adaptive");
    expect(g.gains.kd).toEqual([20, 9, 10]);
    expect(g.other).toEqual(["physics.dt", "vehicle.mass"]);
    const e = rowExperiment(s, r, { kd: [20, 10, 10], lambda: [25, 20, 20] });
    expect(e).toEqual({ scenario: "paper-table4", controller: "adaptive", overrides: { "physics.dt": 0.0005, "controllers.adaptive.kd": [20, 9, 10], "vehicle.mass": 17 }, skipped: [] });
  });
  it("a relative draw records a factor: it cannot be rerun", () => {
    const s = montecarlo as SweepSpec;
    const r: ResultLine = { index: 0, status: "ok", parameters: { controller: "pid", I_hat_factor: [1.1, 0.9, 1.2] }, metrics: {} };
    const name = s.parameters!.find((p) => p.distribution)!;
    r.parameters[name.name ?? name.path!] = [1.1, 0.9, 1.2];
    expect(rowExperiment(s, r, live).skipped.length).toBeGreaterThan(0);
  });
});

describe("summary.csv", () => {
  it("numbers by column; empty cells are null", () => {
    const c = summaryColumns("index,seed,status,controllers.pid.kp,steps.settling_2pct_s.max\n0,1,ok,40.0,\n1,2,diverged,160.0,0.49\n");
    expect(c.column("controllers.pid.kp")).toEqual([40, 160]);
    expect(c.column("steps.settling_2pct_s.max")).toEqual([null, 0.49]);
    expect(c.status).toEqual(["ok", "diverged"]);
    expect(c.column("missing")).toEqual([null, null]);
  });
});
