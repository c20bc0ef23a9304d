import { describe, expect, it } from "vitest";
import { fmtDuration, sweepFromEvent, SweepTracker, type SweepProgress } from "../src/sweeps";

const ev = (o: Partial<SweepProgress>): SweepProgress => ({ id: "w1", status: "running", done: 0, total: 100, runs_per_s: 0, eta_s: 0, ...o });

describe("sweepFromEvent", () => {
  it("takes the event's fields", () => {
    const m = { type: "event", event: "sweep", id: "w1", status: "running", done: 40, total: 100, runs_per_s: 20, eta_s: 3 };
    expect(sweepFromEvent(m)).toEqual({ id: "w1", status: "running", done: 40, total: 100, runs_per_s: 20, eta_s: 3 });
  });
  it("needs an id and a status; missing or non-finite numbers are 0", () => {
    expect(sweepFromEvent({ event: "sweep", status: "running" })).toBeNull();
    expect(sweepFromEvent({ event: "sweep", id: "w1", status: "queued", runs_per_s: null, eta_s: Infinity })).toEqual(ev({ status: "queued", total: 0 }));
  });
});

describe("fmtDuration", () => {
  it("rounds to seconds, then minutes and hours", () => {
    expect(fmtDuration(0.4)).toBe("0 s");
    expect(fmtDuration(42.6)).toBe("43 s");
    expect(fmtDuration(200)).toBe("3 min 20 s");
    expect(fmtDuration(7505)).toBe("2 h 05 min");
    expect(fmtDuration(-3)).toBe("0 s");
  });
});

describe("SweepTracker", () => {
  it("is silent before any sweep", () => {
    expect(new SweepTracker().text()).toBe("");
  });
  it("shows the running sweep's progress, rate and ETA, and the queued ones", () => {
    const s = new SweepTracker();
    expect(s.apply(ev({ id: "w2", status: "queued" }))).toBe(true);
    expect(s.text()).toBe("sweeps: 1 queued");
    s.apply(ev({ status: "running", done: 340, total: 1000, runs_per_s: 52.14, eta_s: 12.7 }));
    expect(s.text()).toBe("sweep w1: 340/1000 runs · 52.1 runs/s · ETA 13 s · 1 queued");
  });
  it("leaves out the rate until the first progress event", () => {
    const s = new SweepTracker();
    s.apply(ev({ done: 0, total: 500 }));
    expect(s.text()).toBe("sweep w1: 0/500 runs");
  });
  it("says when the status changed, not at each progress event", () => {
    const s = new SweepTracker();
    expect(s.apply(ev({ done: 10 }))).toBe(true);
    expect(s.apply(ev({ done: 20, runs_per_s: 20, eta_s: 4 }))).toBe(false);
    expect(s.apply(ev({ status: "done", done: 100 }))).toBe(true);
    expect(s.apply(ev({ status: "done", done: 100 }))).toBe(false);
  });
  it("shows the last sweep that ended while nothing runs", () => {
    const s = new SweepTracker();
    s.apply(ev({ done: 50 }));
    s.apply(ev({ status: "failed", done: 60 }));
    expect(s.text()).toBe("sweep w1 failed: 60/100 runs");
    s.apply(ev({ id: "w3", done: 1, total: 8, runs_per_s: 2, eta_s: 3.5 }));
    expect(s.text()).toBe("sweep w3: 1/8 runs · 2.00 runs/s · ETA 4 s");
  });
  it("learns from GET /api/sweeps what started or ended while the page was away", () => {
    const s = new SweepTracker();
    s.apply(ev({ id: "w0", done: 3, runs_per_s: 1, eta_s: 97 }));
    s.sync([
      { id: "w0", status: "done", runs: 100, done: 100 },
      { id: "w1", status: "running", runs: 50, done: 7 },
      { id: "w2", status: "queued", runs: 9, done: 0 },
    ]);
    expect(s.text()).toBe("sweep w1: 7/50 runs · 1 queued");
  });
  it("keeps what the events said over an older list", () => {
    const s = new SweepTracker();
    s.apply(ev({ done: 40, runs_per_s: 20, eta_s: 3 }));
    s.sync([{ id: "w1", status: "running", runs: 100, done: 10 }]);
    expect(s.text()).toBe("sweep w1: 40/100 runs · 20.0 runs/s · ETA 3 s");
    s.apply(ev({ status: "done", done: 100 }));
    s.sync([{ id: "w1", status: "running", runs: 100, done: 90 }]); // answered before the end
    expect(s.text()).toBe("sweep w1 done: 100/100 runs");
  });
  it("drops an open sweep the list no longer has", () => {
    const s = new SweepTracker();
    s.apply(ev({ status: "queued" }));
    s.sync([]);
    expect(s.text()).toBe("");
  });
});
