// Merging the server's state batches into the sample ring by time, so that the plots have no
// gaps or duplicates whatever order or repetition the batches come in. A batch is a set of
// columns sharing one time column; `seq` increases by one per batch on one connection
// (PROTOCOL.md), and starts again on a new connection.

import type { ColumnRing } from "./ring";

export type MergeResult =
  | { kind: "append"; added: number } // new samples after the newest one held
  | { kind: "insert"; added: number } // a late batch: its missing samples put in time order
  | { kind: "duplicate" } // every sample is already held
  | { kind: "restart" } // time went back on a newer batch: the simulation was reset
  | { kind: "empty" };

/** Row getter: writes column values of batch sample k into `row` (NaN where absent). */
export type RowReader = (k: number, row: Float64Array) => void;

export interface BatchView {
  seq: number;
  t: ArrayLike<number>;
  read: RowReader;
}

const EPS = 1e-9;

/**
 * Decides what a batch means relative to what the ring holds. `lastSeq` is the newest seq
 * merged on the current connection (-1 after a (re)connect).
 */
export function classifyBatch(
  ring: Pick<ColumnRing, "length" | "lastT" | "has">,
  lastSeq: number,
  seq: number,
  t: ArrayLike<number>,
): "append" | "insert" | "duplicate" | "restart" | "empty" {
  const n = t.length;
  if (n === 0) return "empty";
  if (ring.length === 0) return "append";
  if (lastSeq >= 0 && seq <= lastSeq) {
    // A repeat or a late batch of this connection: fill in what is missing, in time order.
    for (let k = 0; k < n; k++) if (!ring.has(t[k], EPS)) return "insert";
    return "duplicate";
  }
  // New data (the server never sends a sample twice): samples after `last` are appended (any
  // before it are held already, or were lost while the connection was down and cannot come
  // back); a batch wholly at or before `last` means the clock went back, a reset, even where
  // its times repeat those of the run before.
  return t[n - 1] > ring.lastT + EPS ? "append" : "restart";
}

/** Merges one batch into the ring; the caller archives and clears the ring on "restart". */
export function mergeBatch(ring: ColumnRing, lastSeq: number, b: BatchView): MergeResult {
  const kind = classifyBatch(ring, lastSeq, b.seq, b.t);
  const row = new Float64Array(ring.cols.length);
  const n = b.t.length;
  if (kind === "empty" || kind === "duplicate" || kind === "restart") return { kind };
  if (kind === "append") {
    let added = 0;
    let last = ring.length ? ring.lastT : -Infinity;
    for (let k = 0; k < n; k++) {
      const tk = b.t[k];
      if (!(tk > last + EPS)) continue; // held already, or out of order within the batch
      b.read(k, row);
      ring.push(tk, row);
      last = tk;
      added++;
    }
    return { kind, added };
  }
  // insert: rebuild the tail from the first late sample on, in time order, without repeats.
  let first = Infinity;
  for (let k = 0; k < n; k++) first = Math.min(first, b.t[k]);
  const from = ring.lowerBound(first - EPS);
  const tail = ring.copyRange(from, ring.length);
  ring.truncate(from);
  const order = Array.from({ length: n }, (_, k) => k).sort((a, c) => b.t[a] - b.t[c]);
  const tailRow = new Float64Array(ring.cols.length);
  let i = 0;
  let j = 0;
  let added = 0;
  let last = ring.length ? ring.lastT : -Infinity;
  while (i < tail.length || j < order.length) {
    const ti = i < tail.length ? tail.tAt(i) : Infinity;
    const tj = j < order.length ? b.t[order[j]] : Infinity;
    if (ti <= tj) {
      if (ti > last + EPS) {
        for (let c = 0; c < tail.cols.length; c++) tailRow[c] = tail.valueAt(c, i);
        ring.push(ti, tailRow);
        last = ti;
      }
      i++;
    } else {
      if (tj > last + EPS) {
        b.read(order[j], row);
        ring.push(tj, row);
        last = tj;
        added++;
      }
      j++;
    }
  }
  return { kind, added };
}
