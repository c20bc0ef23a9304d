import { describe, expect, it } from "vitest";
import { cellText, fixed, gainsText, namesFor, segmentRows, verdict, type CompareRun } from "../src/compare";
import type { SegmentMetrics } from "../src/protocol";

const axis = (defined: boolean) => ({ defined, step_deg: defined ? 10 : 0, settling_2pct_s: null, settling_5pct_s: null, rise_s: null, overshoot_pct: null, steady_state_error_deg: 0, iae_deg_s: 0 });

function seg(index: number, s2: number | null, step = true, extra: Partial<SegmentMetrics> = {}): SegmentMetrics {
  return {
    index, t_start_s: 5 * index, t_end_s: 5 * index + 5, target_deg: [0, 10 * index, 0], settling_2pct_s: s2, settling_5pct_s: s2, max_overshoot_pct: 1,
    axes: { roll: axis(false), pitch: axis(step), yaw: axis(false) } as SegmentMetrics["axes"],
    geodesic_iae_deg_s: 1, final_error_deg: 0, control_energy_N2m2s: 10, peak_torque_Nm: 20, saturated_share: 0.01, contact_share: 0, samples: 5000, ...extra,
  };
}

const run = (controller: string, segs: SegmentMetrics[], label = controller): CompareRun => ({ key: `exp:${label}`, label, controller, scenario: "s", gains: null, segments: segs });

describe("verdict (compare_tables in io/metrics_tables.cpp)", () => {
  it("counts the steps from the PID's segments and names the faster one", () => {
    const p = run("pid", [seg(0, null, false), seg(1, 0.5), seg(2, null)]);
    const a = run("adaptive", [seg(0, null, false), seg(1, 0.3), seg(2, 0.4)]);
    const want = "the adaptive controller settles faster: 2 % settling in 2 of 2 steps for the adaptive controller, 1 of 2 for the PID; mean over the 1 both settled: adaptive 0.30 s, PID 0.50 s";
    expect(verdict(p, a)).toBe(want);
    // The order the runs are chosen in does not change the CLI's roles.
    expect(verdict(a, p)).toBe(want);
  });
  it("a tie in steps goes to the lower mean over the steps both settle", () => {
    const p = run("pid", [seg(1, 0.2), seg(2, 0.3)]);
    const a = run("adaptive", [seg(1, 0.4), seg(2, 0.3)]);
    expect(verdict(p, a)).toBe("the intrinsic PID settles faster: 2 % settling in 2 of 2 steps for the adaptive controller, 2 of 2 for the PID; mean over the 2 both settled: adaptive 0.35 s, PID 0.25 s");
  });
  it("an exact tie, nobody settling, no step", () => {
    expect(verdict(run("pid", [seg(1, 0.2)]), run("adaptive", [seg(1, 0.2)]))).toBe("a tie: 2 % settling in 1 of 1 steps for the adaptive controller, 1 of 1 for the PID; mean over the 1 both settled: adaptive 0.20 s, PID 0.20 s");
    expect(verdict(run("pid", [seg(1, null)]), run("adaptive", [seg(1, null)]))).toBe("neither controller settles to 2 % in any step");
    expect(verdict(run("pid", [seg(0, null, false)]), run("adaptive", [seg(0, null, false)]))).toBe("no setpoint step in this schedule, nothing to compare");
  });
  it("two runs of one controller are named by their labels", () => {
    const x = run("pid", [seg(1, 0.5)], "A"), y = run("pid", [seg(1, null)], "B");
    expect(namesFor(x, y)).toEqual([{ long: "A", short: "A" }, { long: "B", short: "B" }]);
    expect(verdict(x, y)).toBe("A settles faster: 2 % settling in 0 of 1 steps for B, 1 of 1 for A");
  });
});

describe("segmentRows", () => {
  it("compares min(n) segments, deltas from the first run, none where a value is not a number", () => {
    const a = run("pid", [seg(0, null, false), seg(1, 0.5, true, { peak_torque_Nm: 30 }), seg(2, 1)], "a");
    const b = run("adaptive", [seg(0, null, false), seg(1, null, true, { peak_torque_Nm: 45.5, saturated_share: 0.25 })], "b");
    const rows = segmentRows([a, b]);
    expect(rows.map((r) => r.index)).toEqual([0, 1]);
    expect(rows[0].cells.settling_2pct_s).toEqual([{ value: undefined, delta: null }, { value: undefined, delta: null }]);
    expect(rows[1].cells.settling_2pct_s).toEqual([{ value: 0.5, delta: 0 }, { value: null, delta: null }]);
    expect(rows[1].cells.peak_torque_Nm[1]).toEqual({ value: 45.5, delta: 15.5 });
    expect(rows[1].cells.saturated_pct[1].value).toBe(25);
  });
});

describe("pairSegments", () => {
  it("pairs by the schedule's index: a run kept from segment 2 meets segment 2 of the others", () => {
    const whole = run("pid", [seg(0, null, false), seg(1, 0.5), seg(2, 0.7), seg(3, 0.9)], "whole");
    const part = run("pid", [seg(2, 0.4), seg(3, null)], "part");
    expect(segmentRows([whole, part]).map((r) => r.index)).toEqual([2, 3]);
    expect(segmentRows([whole, part])[0].cells.settling_2pct_s[1].delta).toBeCloseTo(-0.3, 12);
    expect(verdict(whole, part)).toBe("whole settles faster: 2 % settling in 1 of 2 steps for part, 2 of 2 for whole; mean over the 1 both settled: part 0.40 s, whole 0.70 s");
  });
});

describe("cells as the CLI prints them", () => {
  it("n/a, not settled, %.Nf", () => {
    expect(cellText(undefined, 3)).toBe("n/a");
    expect(cellText(null, 3)).toBe("not settled");
    expect(cellText(0.4250000000000004, 3)).toBe("0.425");
    expect(cellText(4.29e-12, 1)).toBe("0.0");
    expect(fixed(-1e-9, 3)).toBe("0.000");
    expect(fixed(-0.5, 1)).toBe("-0.5");
  });
  it("gains in one line, only the keys asked for", () => {
    expect(gainsText({ kp: [60, 60, 45], kd: [35, 35, 25], error_frame: "body", inertia_estimate_from: "vehicle" }, ["kp", "error_frame"])).toBe("kp [60, 60, 45] · error_frame body");
    expect(gainsText(null)).toBe("gains unknown");
  });
});
