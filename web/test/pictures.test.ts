import { describe, expect, it } from "vitest";
import { CAMERAS, parseSimTime, reportPath, snapshotFilename } from "../src/pictures";

describe("parseSimTime", () => {
  it("reads the server's %.6f seconds", () => {
    expect(parseSimTime("12.345000")).toBe(12.345);
    expect(parseSimTime("0.000000")).toBe(0);
  });
  it("gives null for a missing or malformed header", () => {
    for (const h of [null, "", "  ", "abc", "NaN", "Infinity"]) expect(parseSimTime(h)).toBeNull();
  });
});

describe("snapshotFilename", () => {
  it("names the time to the millisecond and the camera", () => {
    expect(snapshotFilename(12.345, "iso")).toBe("auvtune-snapshot-t12.345-iso.png");
    expect(snapshotFilename(0, "chase")).toBe("auvtune-snapshot-t0.000-chase.png");
    expect(snapshotFilename(7.0004999, "top")).toBe("auvtune-snapshot-t7.000-top.png");
  });
  it("leaves the time out when the server gave none", () => {
    expect(snapshotFilename(null, "side")).toBe("auvtune-snapshot-side.png");
  });
  it("covers the server's four cameras", () => {
    expect([...CAMERAS]).toEqual(["iso", "side", "top", "chase"]);
  });
});

describe("reportPath", () => {
  it("is the experiment's report, the id escaped", () => {
    expect(reportPath("e-20240101-0001")).toBe("/api/experiments/e-20240101-0001/report");
    expect(reportPath("a/b")).toBe("/api/experiments/a%2Fb/report");
  });
});
