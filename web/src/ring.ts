// A fixed-capacity ring of samples stored column-wise: one Float64 time column and Float32
// value columns. Memory is allocated once, so however long the page runs it holds at most
// `capacity` samples; the oldest fall off as new ones arrive.
//
// Lazy columns (those of plant parts that may never be switched on: measured angles, thrust
// per thruster, ...) share one all-NaN column until their first number arrives; only then do
// they get storage of their own. Readers see NaN either way.

export class ColumnRing {
  readonly names: readonly string[];
  readonly capacity: number;
  readonly t: Float64Array;
  readonly cols: Float32Array[];
  readonly lazy: readonly string[];
  private readonly index = new Map<string, number>();
  private readonly nanCol: Float32Array | null; // shared by every lazy column without storage
  private start = 0; // physical position of logical sample 0
  private len = 0;

  constructor(names: readonly string[], capacity: number, lazy: readonly string[] = []) {
    if (!(capacity >= 1)) throw new RangeError(`capacity ${capacity} must be at least 1`);
    this.names = names;
    this.lazy = lazy;
    this.capacity = Math.floor(capacity);
    this.t = new Float64Array(this.capacity);
    const isLazy = new Set(lazy);
    this.nanCol = lazy.length ? new Float32Array(this.capacity).fill(NaN) : null;
    this.cols = names.map((n) => (isLazy.has(n) ? this.nanCol! : new Float32Array(this.capacity)));
    names.forEach((n, i) => this.index.set(n, i));
  }

  /** Whether column c has storage (a lazy column gets it with its first number). */
  allocated(c: number): boolean {
    return this.cols[c] !== this.nanCol;
  }

  get length(): number {
    return this.len;
  }

  /** Column number of `name`, or -1. */
  col(name: string): number {
    return this.index.get(name) ?? -1;
  }

  /** Physical slot of logical sample i (0 = oldest). */
  slot(i: number): number {
    const p = this.start + i;
    return p >= this.capacity ? p - this.capacity : p;
  }

  tAt(i: number): number {
    return this.t[this.slot(i)];
  }

  valueAt(c: number, i: number): number {
    return this.cols[c][this.slot(i)];
  }

  get firstT(): number {
    return this.len ? this.tAt(0) : NaN;
  }

  get lastT(): number {
    return this.len ? this.tAt(this.len - 1) : NaN;
  }

  clear(): void {
    this.start = 0;
    this.len = 0;
  }

  /** Drops samples from logical index i on (keeps the oldest i). */
  truncate(i: number): void {
    this.len = Math.max(0, Math.min(this.len, i));
  }

  /**
   * Appends one sample. `values[c]` is column c's value (NaN where absent). When full, the
   * oldest sample is overwritten.
   */
  push(t: number, values: ArrayLike<number>): void {
    let p: number;
    if (this.len < this.capacity) {
      p = this.slot(this.len);
      this.len++;
    } else {
      p = this.start;
      this.start = this.start + 1 === this.capacity ? 0 : this.start + 1;
    }
    this.t[p] = t;
    const cols = this.cols;
    for (let c = 0; c < cols.length; c++) {
      const v = values[c];
      if (cols[c] === this.nanCol) {
        if (Number.isNaN(v)) continue;
        cols[c] = new Float32Array(this.capacity).fill(NaN);
      }
      cols[c][p] = v;
    }
  }

  /** First logical index whose time is >= t (length if none). */
  lowerBound(t: number): number {
    let lo = 0;
    let hi = this.len;
    while (lo < hi) {
      const mid = (lo + hi) >>> 1;
      if (this.tAt(mid) < t) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }

  /** Logical index of the sample nearest to t, or -1 when empty. */
  nearest(t: number): number {
    if (!this.len) return -1;
    const i = this.lowerBound(t);
    if (i === 0) return 0;
    if (i === this.len) return this.len - 1;
    return t - this.tAt(i - 1) <= this.tAt(i) - t ? i - 1 : i;
  }

  /** Whether a sample lies within eps of t. */
  has(t: number, eps = 1e-9): boolean {
    const i = this.nearest(t);
    return i >= 0 && Math.abs(this.tAt(i) - t) <= eps;
  }

  /** A new ring, exactly sized, holding logical samples [i0, i1). */
  copyRange(i0: number, i1: number): ColumnRing {
    const a = Math.max(0, i0);
    const b = Math.min(this.len, i1);
    const out = new ColumnRing(this.names, Math.max(1, b - a), this.lazy);
    const row = new Float64Array(this.cols.length);
    for (let i = a; i < b; i++) {
      const p = this.slot(i);
      for (let c = 0; c < this.cols.length; c++) row[c] = this.cols[c][p];
      out.push(this.t[p], row);
    }
    return out;
  }
}
