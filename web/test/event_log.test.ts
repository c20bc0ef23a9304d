import { describe, expect, it } from "vitest";
import { contactText, diffText, LogModel } from "../src/event_log";

describe("LogModel", () => {
  it("consecutive contact events are one line with a count and a duration", () => {
    const m = new LogModel();
    m.add("setpoint", "segment 9 at t = 45.00 s");
    for (let i = 0; i < 10; i++) m.contact(i % 2 === 0, 67 + 0.015 * i);
    expect(m.lines.length).toBe(2);
    expect(m.lines[1].contacts).toEqual({ begins: 5, ends: 5, t0: 67, t1: 67 + 0.015 * 9 });
    expect(m.lines[1].text).toBe("contact ×10 (5 begin, 5 end) over 0.135 s from t = 67.00 s");
    // Another event ends the group; the next contact starts a new line.
    m.add("gains", "pid gains set by you");
    m.contact(true, 70);
    expect(m.lines.map((l) => l.kind)).toEqual(["setpoint", "contact", "gains", "contact"]);
    expect(m.lines[3].text).toBe("contact begin at t = 70.00 s");
  });
  it("keeps the last `max` lines", () => {
    const m = new LogModel(3);
    for (let i = 0; i < 5; i++) m.add("run", `line ${i}`);
    expect(m.lines.map((l) => l.text)).toEqual(["line 2", "line 3", "line 4"]);
  });
});

describe("diffText", () => {
  it("old → new for the keys that changed only", () => {
    expect(diffText({ kp: [60, 60, 45], kd: [35, 35, 25], error_frame: "body" }, { kp: [120, 60, 45], kd: [35, 35, 25], error_frame: "ned" })).toBe("kp [60, 60, 45] → [120, 60, 45], error_frame body → ned");
    expect(diffText(undefined, { kp: [1, 2, 3] })).toBe("kp [1, 2, 3]");
    expect(diffText({ kp: [1, 2, 3] }, { kp: [1, 2, 3] })).toBe("no value changed");
  });
  it("a single contact says which", () => {
    expect(contactText({ begins: 0, ends: 1, t0: 3, t1: 3 })).toBe("contact end at t = 3.00 s");
  });
});
