// What the header says about the run: the real-time factor from the server's clocks, and one
// health badge from the server's missed deadlines (GET /api/health) and the
// batches this page lost. Pure, so that the wording is unit-tested.

/**
 * Simulated seconds per wall-clock second over the last `windowMs`, from (server uptime, sim
 * time) pairs of GET /api/health: both clocks are the server's, so neither the network nor a
 * page busy catching up on batches (which made the page's own clock read 6x at 1x) distorts it.
 */
export class RealTimeFactor {
  private readonly samples: { wallMs: number; simS: number }[] = [];
  constructor(private readonly windowMs = 6000) {}

  add(wallMs: number, simS: number): void {
    const last = this.samples.at(-1);
    // A reset (sim time going back) or a restarted server starts the measurement again.
    if (last && (simS < last.simS || wallMs < last.wallMs)) this.samples.length = 0;
    this.samples.push({ wallMs, simS });
    while (this.samples.length > 2 && wallMs - this.samples[1].wallMs >= this.windowMs) this.samples.shift();
  }

  /** NaN until the readings span half a window. */
  value(): number {
    const a = this.samples[0];
    const b = this.samples.at(-1);
    if (!a || !b || b.wallMs - a.wallMs < this.windowMs / 2) return NaN;
    return (b.simS - a.simS) / ((b.wallMs - a.wallMs) / 1000);
  }
}

export function rtfText(rtf: number, running: boolean): string {
  if (!running) return "0× real time"; // the running/paused pill beside it says why
  if (!Number.isFinite(rtf)) return "× real time –";
  return `${rtf < 10 ? rtf.toFixed(2) : rtf.toFixed(0)}× real time`;
}

export interface HealthInput {
  missedDeadlines: number; // the server's count since it started (GET /api/health sim.missed_deadlines)
  missedRecent: number; // how many of those in the last `recentS` seconds
  maxLagS: number; // the worst lateness the server saw (sim.max_lag_s)
  dropped: number; // state batches this page did not get (dropped messages and seq gaps)
  droppedRecent: number;
  fault: string | null;
  recentS: number;
}

export interface HealthBadge {
  level: "ok" | "warn" | "bad";
  text: string;
  title: string;
}

/**
 * Warn while deadlines are being missed or batches dropped (in the last `recentS` seconds);
 * afterwards the badge is ok again but keeps the totals, so a busy spell is not forgotten.
 */
export function healthBadge(x: HealthInput): HealthBadge {
  const parts: string[] = [];
  if (x.missedDeadlines > 0) parts.push(`${x.missedDeadlines} deadline${x.missedDeadlines === 1 ? "" : "s"} missed`);
  if (x.dropped > 0) parts.push(`${x.dropped} batch${x.dropped === 1 ? "" : "es"} dropped`);
  const title =
    "A deadline is missed when the simulation falls more than one batch period (20 ms) behind real time " +
    `(worst lateness ${(x.maxLagS * 1000).toFixed(0)} ms since the server started); ` +
    "dropped batches are state messages this page did not receive (too slow to read them).";
  if (x.fault) return { level: "bad", text: `fault`, title: `${x.fault}. ${title}` };
  if (x.missedRecent > 0 || x.droppedRecent > 0) {
    // Short, to stay on the header's one line: "(+3 in 30 s)" per figure that rose.
    const recent: string[] = [];
    if (x.missedRecent > 0) recent.push(`+${x.missedRecent}`);
    if (x.droppedRecent > 0) recent.push(`+${x.droppedRecent}`);
    return { level: "warn", text: `⚠ ${parts.join(", ")} (${recent.join(", ")} in ${x.recentS} s)`, title };
  }
  return { level: "ok", text: parts.length ? `healthy · ${parts.join(", ")} earlier` : "healthy", title };
}

/** Counts seen over time, for "how many in the last N seconds". */
export class RecentCounter {
  private readonly seen: { ms: number; n: number }[] = [];
  constructor(private readonly windowMs: number) {}
  /** The total now; returns how much it rose within the window. */
  add(ms: number, total: number): number {
    const last = this.seen.at(-1);
    if (last && total < last.n) this.seen.length = 0; // a restarted server counts from 0
    this.seen.push({ ms, n: total });
    while (this.seen.length > 1 && ms - this.seen[0].ms > this.windowMs) this.seen.shift();
    // The baseline is the oldest reading inside the window (the first reading after a page
    // load is its own baseline: what happened before is "earlier", not "recent").
    return total - this.seen[0].n;
  }
}
