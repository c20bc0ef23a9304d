import { describe, expect, it } from "vitest";
import { ColumnRing } from "../src/ring";
import { classifyBatch, mergeBatch, type BatchView } from "../src/merge";

// A batch of samples k0..k1-1 at 1 kHz whose value column is the sample number.
function batch(seq: number, k0: number, k1: number): BatchView {
  const t = Array.from({ length: k1 - k0 }, (_, i) => (k0 + i) / 1000);
  return { seq, t, read: (k, row) => (row[0] = k0 + k) };
}

function values(r: ColumnRing): number[] {
  return Array.from({ length: r.length }, (_, i) => r.valueAt(0, i));
}

function assertContinuous(r: ColumnRing): void {
  for (let i = 1; i < r.length; i++) expect(r.tAt(i)).toBeGreaterThan(r.tAt(i - 1));
}

describe("mergeBatch", () => {
  it("appends batches in order", () => {
    const r = new ColumnRing(["k"], 100);
    expect(mergeBatch(r, -1, batch(1, 0, 20))).toEqual({ kind: "append", added: 20 });
    expect(mergeBatch(r, 1, batch(2, 20, 40))).toEqual({ kind: "append", added: 20 });
    expect(values(r)).toEqual(Array.from({ length: 40 }, (_, i) => i));
  });

  it("drops repeated samples of an overlapping batch", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(1, 0, 20));
    expect(mergeBatch(r, 1, batch(2, 10, 30))).toEqual({ kind: "append", added: 10 });
    expect(values(r)).toEqual(Array.from({ length: 30 }, (_, i) => i));
  });

  it("ignores a batch it holds already", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(1, 0, 20));
    mergeBatch(r, 1, batch(2, 20, 40));
    expect(mergeBatch(r, 2, batch(1, 0, 20))).toEqual({ kind: "duplicate" });
    expect(mergeBatch(r, 2, batch(2, 20, 40))).toEqual({ kind: "duplicate" });
    expect(r.length).toBe(40);
  });

  it("puts a late batch back in time order, with no gap and no duplicate", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(1, 0, 20));
    mergeBatch(r, 1, batch(3, 40, 60)); // batch 2 is late
    expect(r.length).toBe(40);
    expect(mergeBatch(r, 3, batch(2, 20, 40))).toEqual({ kind: "insert", added: 20 });
    expect(values(r)).toEqual(Array.from({ length: 60 }, (_, i) => i));
    assertContinuous(r);
    // and its repeat changes nothing
    expect(mergeBatch(r, 3, batch(2, 20, 40)).kind).toBe("duplicate");
    expect(r.length).toBe(60);
  });

  it("reports a restart when a newer batch goes back in time (a reset)", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(1, 500, 520));
    expect(mergeBatch(r, 1, batch(2, 0, 20))).toEqual({ kind: "restart" });
    expect(r.length).toBe(20); // untouched: the caller archives, clears, merges again
  });

  it("after a reconnect (seq from 1 again) appends newer samples, and sees a reset as one", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(40, 0, 20));
    expect(mergeBatch(r, -1, batch(1, 30, 50))).toEqual({ kind: "append", added: 20 });
    expect(classifyBatch(r, -1, 1, [0.001, 0.002])).toBe("restart");
  });

  it("sees a reset whose times repeat those of the run before", () => {
    const r = new ColumnRing(["k"], 100);
    mergeBatch(r, -1, batch(1, 0, 20));
    mergeBatch(r, 1, batch(2, 20, 40));
    expect(mergeBatch(r, 2, batch(3, 0, 20))).toEqual({ kind: "restart" });
  });

  it("skips samples out of order inside one batch", () => {
    const r = new ColumnRing(["k"], 100);
    const b: BatchView = { seq: 1, t: [0.001, 0.003, 0.002, 0.004], read: (k, row) => (row[0] = k) };
    expect(mergeBatch(r, -1, b)).toEqual({ kind: "append", added: 3 });
    assertContinuous(r);
  });

  it("an empty batch changes nothing", () => {
    const r = new ColumnRing(["k"], 100);
    expect(mergeBatch(r, -1, { seq: 1, t: [], read: () => {} })).toEqual({ kind: "empty" });
  });

  it("keeps merging into a full ring", () => {
    const r = new ColumnRing(["k"], 50);
    for (let s = 0; s < 10; s++) mergeBatch(r, s, batch(s + 1, s * 20, s * 20 + 20));
    expect(r.length).toBe(50);
    expect(r.valueAt(0, 49)).toBe(199);
    assertContinuous(r);
  });
});
