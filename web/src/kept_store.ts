// Kept runs outlive the page (issue 16): every pinned run (Keep run, Keep segment, an
// experiment kept for overlay) goes to IndexedDB with its gains, scenario and metrics, comes
// back on the next load, and is deleted from the database when it is removed from the Runs list.

import { api } from "./api";
import type { SegmentMetrics } from "./protocol";
import type { Column, KeptRun, Telemetry } from "./telemetry";

/** What a kept run was, beside its samples. */
export interface RunStamp {
  controller: string;
  scenario: string;
  gains: Record<string, unknown> | null;
  segments: SegmentMetrics[];
  experiment?: string; // the experiment's id when it is one
}

/**
 * What a run being kept ran with: an experiment's from the server (its label names it), a live
 * run's from the page now: the scenario, the live gains, and the finished segments inside it.
 */
export async function stampOf(
  run: Pick<KeptRun, "kind" | "label" | "controller" | "t0" | "t1">,
  live: { scenario: string; gains: Record<string, Record<string, unknown>> | null; segments: readonly SegmentMetrics[] },
): Promise<RunStamp> {
  const exp = /^experiment (\S+)/.exec(run.label);
  if (run.kind === "experiment" && exp) {
    const d = await api<{ controller: string; scenario: string; config?: { controllers?: Record<string, Record<string, unknown>> }; metrics?: { segments: SegmentMetrics[] } }>("GET", `/api/experiments/${exp[1]}`);
    return { controller: d.controller, scenario: d.scenario, gains: d.config?.controllers?.[d.controller] ?? null, segments: d.metrics?.segments ?? [], experiment: exp[1] };
  }
  const t1 = run.t1 ?? Infinity;
  return {
    controller: run.controller, scenario: live.scenario, gains: live.gains?.[run.controller] ?? null,
    segments: live.segments.filter((s) => s.t_start_s >= run.t0 - 1e-6 && s.t_end_s <= t1 + 1e-3),
  };
}

interface StoredRun {
  key: string;
  label: string;
  kind: string;
  t0: number;
  t1: number;
  saved: number; // ms since 1970
  stamp: RunStamp;
  t: Float64Array;
  cols: Record<string, Float32Array>;
}

const DB = "auvtune";
const STORE = "kept-runs";

function open(): Promise<IDBDatabase> {
  return new Promise((resolve, reject) => {
    const req = indexedDB.open(DB, 1);
    req.onupgradeneeded = () => req.result.createObjectStore(STORE, { keyPath: "key" });
    req.onsuccess = () => resolve(req.result);
    req.onerror = () => reject(req.error);
  });
}

function tx<T>(db: IDBDatabase, mode: IDBTransactionMode, fn: (s: IDBObjectStore) => IDBRequest<T>): Promise<T> {
  return new Promise((resolve, reject) => {
    const t = db.transaction(STORE, mode);
    const req = fn(t.objectStore(STORE));
    t.oncomplete = () => resolve(req.result);
    t.onerror = () => reject(t.error);
  });
}

export class KeptStore {
  /** Run id (this page's) -> its stamp and database key. */
  readonly stamps = new Map<number, RunStamp & { key: string }>();
  private db: IDBDatabase | null = null;
  private seen = -1;
  private readonly loading: Promise<void>;
  version = 0; // bumps when the list of stored runs changes
  error = "";

  constructor(
    private readonly tm: Telemetry,
    /** The stamp of a live run being kept now; experiments fill theirs from the server. */
    private readonly stampNow: (run: KeptRun) => Promise<RunStamp>,
  ) {
    this.loading = this.load();
    setInterval(() => void this.sync(), 500);
  }

  ready(): Promise<void> {
    return this.loading;
  }

  private async load(): Promise<void> {
    try {
      this.db = await open();
      const all = await tx<StoredRun[]>(this.db, "readonly", (s) => s.getAll() as IDBRequest<StoredRun[]>);
      all.sort((a, b) => a.saved - b.saved);
      for (const r of all) {
        const cols = new Map<Column, Float32Array>(Object.entries(r.cols) as [Column, Float32Array][]);
        const run = this.tm.addRun({ kind: r.kind, controller: r.stamp.controller, t0: r.t0, t1: r.t1, pinned: true, overlay: false, t: r.t, cols, label: r.label });
        this.stamps.set(run.id, { ...r.stamp, key: r.key });
      }
      this.seen = -1;
      this.version++;
    } catch (e) {
      this.error = `kept runs are not saved in this browser: ${(e as Error).message ?? e}`;
    }
  }

  /** Pinned runs not yet stored are stored; stored runs no longer listed are deleted. */
  private syncing = false;
  async sync(): Promise<void> {
    if (!this.db || this.syncing || this.seen === this.tm.runsVersion) return;
    this.syncing = true;
    this.seen = this.tm.runsVersion;
    try {
      const ids = new Set(this.tm.runs.map((r) => r.id));
      for (const [id, s] of [...this.stamps]) {
        if (ids.has(id)) continue;
        this.stamps.delete(id);
        await tx(this.db, "readwrite", (st) => st.delete(s.key));
        this.version++;
      }
      for (const r of this.tm.runs) {
        if (!r.pinned || this.stamps.has(r.id)) continue;
        const stamp = await this.stampNow(r);
        const key = `${Date.now().toString(36)}-${r.id}`;
        const cols: Record<string, Float32Array> = {};
        for (const [k, v] of r.cols) cols[k] = v;
        const stored: StoredRun = { key, label: r.label, kind: r.kind, t0: r.t0, t1: r.t1 ?? r.t0, saved: Date.now(), stamp, t: r.t, cols };
        await tx(this.db, "readwrite", (st) => st.put(stored));
        this.stamps.set(r.id, { ...stamp, key });
        this.version++;
      }
    } catch (e) {
      this.error = `saving kept runs failed: ${(e as Error).message ?? e}`;
    } finally {
      this.syncing = false;
    }
  }

  /** The kept runs that are stored, with their stamps, oldest first. */
  list(): { run: KeptRun; stamp: RunStamp }[] {
    return this.tm.runs.filter((r) => this.stamps.has(r.id)).map((r) => ({ run: r, stamp: this.stamps.get(r.id)! }));
  }
}
