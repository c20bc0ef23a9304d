// Turning the samples in view into what a plot draws. A plot a few hundred pixels wide cannot
// show 30,000 samples per series; drawing them all costs far more than the picture is worth.
// Each pixel column (bucket) keeps its first-occurring and last-occurring extreme (min and
// max, in time order), so peaks and steps survive exactly while the point count stays at
// two per pixel. Readouts use the raw samples, not these.

import type { ColumnRing } from "./ring";

export interface PlotData {
  x: number[];
  ys: (number | null)[][];
}

/** Samples [i0, i1) of columns `cols`, at most about 2 * buckets points per series. */
export function decimate(
  ring: ColumnRing,
  i0: number,
  i1: number,
  buckets: number,
  cols: readonly number[],
  out?: PlotData,
): PlotData {
  const res: PlotData = out ?? { x: [], ys: cols.map(() => []) };
  res.x.length = 0;
  while (res.ys.length < cols.length) res.ys.push([]);
  res.ys.length = cols.length;
  for (const y of res.ys) y.length = 0;
  const a = Math.max(0, i0);
  const b = Math.min(ring.length, i1);
  const n = b - a;
  if (n <= 0) return res;
  const nb = Math.max(1, Math.floor(buckets));
  if (n <= 2 * nb) {
    for (let i = a; i < b; i++) {
      const p = ring.slot(i);
      res.x.push(ring.t[p]);
      for (let s = 0; s < cols.length; s++) {
        const v = ring.cols[cols[s]][p];
        res.ys[s].push(Number.isNaN(v) ? null : v);
      }
    }
    return res;
  }
  // Walk the ring's storage directly: logical j is at physical (base + j) mod capacity.
  const cap = ring.capacity;
  const base = ring.slot(0);
  const t = ring.t;
  const phys = (j: number) => {
    const p = base + j;
    return p >= cap ? p - cap : p;
  };
  for (let k = 0; k < nb; k++) {
    const j0 = a + Math.floor((k * n) / nb);
    const j1 = a + Math.floor(((k + 1) * n) / nb); // exclusive
    if (j1 <= j0) continue;
    const p0 = phys(j0);
    const p1 = phys(j1 - 1);
    res.x.push(t[p0], t[p1]);
    // The bucket as one or two contiguous runs of storage.
    const wraps = p1 < p0;
    const endA = wraps ? cap : p1 + 1;
    for (let s = 0; s < cols.length; s++) {
      const col = ring.cols[cols[s]];
      let min = Infinity;
      let max = -Infinity;
      let iMin = -1;
      let iMax = -1;
      for (let p = p0; p < endA; p++) {
        const v = col[p];
        if (v < min) {
          min = v;
          iMin = p - p0;
        }
        if (v > max) {
          max = v;
          iMax = p - p0;
        }
      }
      if (wraps) {
        for (let p = 0; p <= p1; p++) {
          const v = col[p];
          if (v < min) {
            min = v;
            iMin = cap - p0 + p;
          }
          if (v > max) {
            max = v;
            iMax = cap - p0 + p;
          }
        }
      }
      const y = res.ys[s];
      if (iMin < 0) {
        y.push(null, null); // all NaN: a gap (Θ̂ while the PID runs)
      } else if (iMin <= iMax) {
        y.push(min, max);
      } else {
        y.push(max, min);
      }
    }
  }
  return res;
}

/** A kept run's samples on the current plot's time axis: run time + offset = plot time. */
export interface OverlaySource {
  t: ArrayLike<number>; // ascending, run-relative
  y: ArrayLike<number>;
}

/** Linear interpolation of `src` at each plot time x - offset; null outside the run. */
export function resample(src: OverlaySource, xs: readonly number[], offset: number, out: (number | null)[] = []): (number | null)[] {
  out.length = 0;
  const n = src.t.length;
  let j = 0;
  for (const x of xs) {
    const tr = x - offset;
    if (n === 0 || tr < src.t[0] || tr > src.t[n - 1]) {
      out.push(null);
      continue;
    }
    while (j + 1 < n && src.t[j + 1] < tr) j++;
    while (j > 0 && src.t[j] > tr) j--; // xs may step back inside a bucket pair
    const t0 = src.t[j];
    const t1 = j + 1 < n ? src.t[j + 1] : t0;
    const y0 = src.y[j];
    const y1 = j + 1 < n ? src.y[j + 1] : y0;
    const v = t1 > t0 ? y0 + ((y1 - y0) * (tr - t0)) / (t1 - t0) : y0;
    out.push(Number.isNaN(v) ? null : v);
  }
  return out;
}

/** `src` at run time `tr` by linear interpolation (the readout's value of an overlaid run); null outside the run. */
export function valueAtTime(src: OverlaySource, tr: number): number | null {
  const n = src.t.length;
  if (n === 0 || !(tr >= src.t[0] && tr <= src.t[n - 1])) return null;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (src.t[mid] <= tr) lo = mid;
    else hi = mid;
  }
  const t0 = src.t[lo];
  const t1 = src.t[hi];
  const v = t1 > t0 ? src.y[lo] + ((src.y[hi] - src.y[lo]) * (tr - t0)) / (t1 - t0) : src.y[lo];
  return Number.isNaN(v) ? null : v;
}
