import { describe, expect, it } from "vitest";
import { ColumnRing } from "../src/ring";

function filled(cap: number, n: number): ColumnRing {
  const r = new ColumnRing(["a", "b"], cap);
  for (let i = 0; i < n; i++) r.push(i * 0.001, [i, -i]);
  return r;
}

describe("ColumnRing", () => {
  it("keeps samples in order below capacity", () => {
    const r = filled(10, 4);
    expect(r.length).toBe(4);
    expect([0, 1, 2, 3].map((i) => r.valueAt(0, i))).toEqual([0, 1, 2, 3]);
    expect(r.firstT).toBe(0);
    expect(r.lastT).toBeCloseTo(0.003);
  });

  it("overwrites the oldest once full and never grows", () => {
    const r = filled(5, 12);
    expect(r.length).toBe(5);
    expect(r.capacity).toBe(5);
    expect(Array.from({ length: 5 }, (_, i) => r.valueAt(0, i))).toEqual([7, 8, 9, 10, 11]);
    expect(Array.from({ length: 5 }, (_, i) => r.valueAt(1, i))).toEqual([-7, -8, -9, -10, -11]);
    expect(r.firstT).toBeCloseTo(0.007);
  });

  it("memory stays bounded over a long run", () => {
    const r = new ColumnRing(["a"], 1000);
    const bytes = r.t.byteLength + r.cols[0].byteLength;
    for (let i = 0; i < 200_000; i++) r.push(i, [i]);
    expect(r.length).toBe(1000);
    expect(r.t.byteLength + r.cols[0].byteLength).toBe(bytes);
    expect(r.lastT).toBe(199_999);
  });

  it("finds times by binary search across the wrap", () => {
    const r = filled(7, 20); // holds 13..19
    expect(r.lowerBound(0)).toBe(0);
    expect(r.lowerBound(0.0155)).toBe(3); // 0.016 is logical 3
    expect(r.lowerBound(1)).toBe(7);
    expect(r.nearest(0.0161)).toBe(3);
    expect(r.has(0.017)).toBe(true);
    expect(r.has(0.0175)).toBe(false);
  });

  it("copies a range into an exact-size ring", () => {
    const r = filled(7, 20);
    const c = r.copyRange(2, 5);
    expect(c.length).toBe(3);
    expect(c.capacity).toBe(3);
    expect([0, 1, 2].map((i) => c.valueAt(0, i))).toEqual([15, 16, 17]);
  });

  it("truncates and clears", () => {
    const r = filled(7, 20);
    r.truncate(2);
    expect(r.length).toBe(2);
    r.push(1, [99, 99]);
    expect(r.valueAt(0, 2)).toBe(99);
    r.clear();
    expect(r.length).toBe(0);
    expect(Number.isNaN(r.lastT)).toBe(true);
  });

  it("rejects a zero capacity", () => {
    expect(() => new ColumnRing(["a"], 0)).toThrow(RangeError);
  });

  it("gives a lazy column memory only with its first number, and reads NaN before", () => {
    const r = new ColumnRing(["a", "f1", "f2"], 100, ["f1", "f2"]);
    expect(r.allocated(0)).toBe(true);
    expect(r.allocated(1)).toBe(false);
    expect(r.cols[1]).toBe(r.cols[2]); // one shared all-NaN column
    r.push(0, [1, NaN, NaN]);
    r.push(0.001, [2, 7, NaN]);
    expect(r.allocated(1)).toBe(true);
    expect(r.allocated(2)).toBe(false);
    expect(r.valueAt(1, 0)).toBeNaN();
    expect(r.valueAt(1, 1)).toBe(7);
    expect(r.valueAt(2, 1)).toBeNaN();
    expect(r.cols[2].every((x) => Number.isNaN(x))).toBe(true); // never written
    const c = r.copyRange(0, 2);
    expect(c.allocated(1)).toBe(true);
    expect(c.allocated(2)).toBe(false);
  });
});
