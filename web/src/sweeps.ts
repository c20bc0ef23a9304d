// Sweeps' progress from the `sweep` events (PROTOCOL.md, Sweeps), as one status line. Pure.

export interface SweepProgress {
  id: string;
  status: string; // queued, running, done, failed
  done: number;
  total: number;
  runs_per_s: number;
  eta_s: number;
}

/** A `sweep` event's fields, or null when it lacks them. */
export function sweepFromEvent(m: Record<string, unknown>): SweepProgress | null {
  if (typeof m.id !== "string" || typeof m.status !== "string") return null;
  const num = (x: unknown) => (typeof x === "number" && Number.isFinite(x) ? x : 0);
  return { id: m.id, status: m.status, done: num(m.done), total: num(m.total), runs_per_s: num(m.runs_per_s), eta_s: num(m.eta_s) };
}

/** 42 s, 3 min 20 s, 2 h 05 min. */
export function fmtDuration(s: number): string {
  const r = Math.max(0, Math.round(s));
  if (r < 60) return `${r} s`;
  if (r < 3600) return `${Math.floor(r / 60)} min ${String(r % 60).padStart(2, "0")} s`;
  return `${Math.floor(r / 3600)} h ${String(Math.floor((r % 3600) / 60)).padStart(2, "0")} min`;
}

function rate(x: number): string {
  return x >= 100 ? x.toFixed(0) : x >= 10 ? x.toFixed(1) : x.toFixed(2);
}

/**
 * The sweeps the page has heard of: the running one (the server runs one at a time), the
 * queued ones, and the last that ended, which the line shows while nothing runs.
 */
export class SweepTracker {
  private readonly open = new Map<string, SweepProgress>();
  private last: SweepProgress | null = null;

  /** Applies an event; returns true when the sweep's status changed (worth a log line). */
  apply(p: SweepProgress): boolean {
    const before = this.open.get(p.id)?.status ?? (this.last?.id === p.id ? this.last.status : undefined);
    if (p.status === "queued" || p.status === "running") this.open.set(p.id, p);
    else {
      this.open.delete(p.id);
      this.last = p;
    }
    return before !== p.status;
  }

  /**
   * Merges `GET /api/sweeps` (after a hello): sweeps that started or ended while the page was
   * away. A sweep the events already told of keeps what they said, unless the list says it
   * ended: the list may be older than the last event, never newer than an end.
   */
  sync(list: readonly { id: string; status: string; runs: number; done: number }[]): void {
    const listed = new Set(list.map((x) => x.id));
    for (const id of this.open.keys()) if (!listed.has(id)) this.open.delete(id); // removed
    for (const x of list) {
      const ended = x.status !== "queued" && x.status !== "running";
      const known = this.open.has(x.id) || this.last?.id === x.id;
      if (ended ? this.open.has(x.id) : !known) this.apply({ id: x.id, status: x.status, done: x.done, total: x.runs, runs_per_s: 0, eta_s: 0 });
    }
  }

  /** The status line; "" when there is nothing to say. */
  text(): string {
    const all = [...this.open.values()];
    const running = all.find((p) => p.status === "running");
    const queued = all.filter((p) => p.status === "queued").length;
    const q = queued ? `${queued} queued` : "";
    if (running) {
      // The rate (and so the ETA) comes with the first progress event, 0.5 s after the start.
      const speed = running.runs_per_s > 0 ? ` · ${rate(running.runs_per_s)} runs/s · ETA ${fmtDuration(running.eta_s)}` : "";
      return `sweep ${running.id}: ${running.done}/${running.total} runs${speed}` + (q && ` · ${q}`);
    }
    if (queued) return `sweeps: ${q}`;
    if (this.last) return `sweep ${this.last.id} ${this.last.status}: ${this.last.done}/${this.last.total} runs`;
    return "";
  }
}
