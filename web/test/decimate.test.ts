import { describe, expect, it } from "vitest";
import { ColumnRing } from "../src/ring";
import { decimate, resample } from "../src/decimate";

function ring(n: number, f: (i: number) => number): ColumnRing {
  const r = new ColumnRing(["y", "nan"], n);
  for (let i = 0; i < n; i++) r.push(i / 1000, [f(i), NaN]);
  return r;
}

describe("decimate", () => {
  it("passes few samples through unchanged", () => {
    const r = ring(10, (i) => i * 2);
    const d = decimate(r, 0, 10, 100, [0]);
    expect(d.x).toHaveLength(10);
    expect(d.ys[0]).toEqual([0, 2, 4, 6, 8, 10, 12, 14, 16, 18]);
  });

  it("keeps each bucket's extremes, so a one-sample spike survives", () => {
    const r = ring(30000, (i) => (i === 12345 ? 100 : Math.sin(i / 1000)));
    const d = decimate(r, 0, 30000, 600, [0]);
    expect(d.x.length).toBeLessThanOrEqual(1200);
    expect(Math.max(...(d.ys[0] as number[]))).toBeCloseTo(100, 5);
    expect(Math.min(...(d.ys[0] as number[]))).toBeCloseTo(Math.min(...Array.from({ length: 30000 }, (_, i) => Math.sin(i / 1000))), 5);
    for (let i = 1; i < d.x.length; i++) expect(d.x[i]).toBeGreaterThanOrEqual(d.x[i - 1]);
  });

  it("orders each bucket's pair by time (a falling edge stays falling)", () => {
    const r = ring(1000, (i) => 1000 - i);
    const d = decimate(r, 0, 1000, 10, [0]);
    const y = d.ys[0] as number[];
    for (let i = 1; i < y.length; i++) expect(y[i]).toBeLessThanOrEqual(y[i - 1]);
  });

  it("turns NaN into gaps", () => {
    const r = ring(5000, (i) => i);
    const d = decimate(r, 0, 5000, 100, [1]);
    expect(d.ys[0].every((v) => v === null)).toBe(true);
    const e = decimate(r, 0, 10, 100, [1]);
    expect(e.ys[0].every((v) => v === null)).toBe(true);
  });

  it("reads only the range asked for, across the ring's wrap", () => {
    const r = new ColumnRing(["y"], 100);
    for (let i = 0; i < 250; i++) r.push(i, [i]);
    const d = decimate(r, 10, 20, 100, [0]);
    expect(d.x).toEqual([160, 161, 162, 163, 164, 165, 166, 167, 168, 169]);
  });
});

describe("resample", () => {
  it("interpolates a kept run onto the plot's times, null outside it", () => {
    const src = { t: [0, 1, 2], y: [0, 10, 20] };
    expect(resample(src, [99, 100, 100.5, 102, 103], 100)).toEqual([null, 0, 5, 20, null]);
  });
});
