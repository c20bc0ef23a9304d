// The pure parts of issue 16's layout and polish half: number formats of the tables and axes,
// the header's real-time factor and health badge, keyboard shortcuts, the theme choice, and an
// overlaid run's value at the cursor.
import { describe, expect, it } from "vitest";
import { axisWidthPx, fmtMetric, hasStep, segmentRow, settleText, tickLabels } from "../src/format";
import { healthBadge, RealTimeFactor, RecentCounter, rtfText } from "../src/header";
import { isTyping, shortcutFor } from "../src/shortcuts";
import { nextPref, parsePref, resolveTheme } from "../src/theme";
import { valueAtTime } from "../src/decimate";

describe("fmtMetric", () => {
  it("prints a tiny overshoot as zero at its decimals, not as an exponent", () => {
    expect(fmtMetric(4.29e-12, 1)).toBe("0.0");
    expect(fmtMetric(-3e-9, 3)).toBe("0.000");
    expect(fmtMetric(12.345, 1)).toBe("12.3");
    expect(fmtMetric(0.0004, 3)).toBe("0.000");
    expect(fmtMetric(0.0006, 3)).toBe("0.001");
  });
  it("keeps huge values narrow and missing ones as a dash", () => {
    expect(fmtMetric(2.5e7, 1)).toBe("2.50e+7");
    expect(fmtMetric(null)).toBe("–");
    expect(fmtMetric(undefined)).toBe("–");
    expect(fmtMetric(NaN)).toBe("–");
  });
});

describe("settleText", () => {
  const level = { axes: { roll: { defined: false }, pitch: { defined: false }, yaw: { defined: false } } };
  const step = { axes: { roll: { defined: false }, pitch: { defined: true }, yaw: { defined: false } } };
  it("says n/a for a segment with no step (segment 0) and not settled for one that has a step", () => {
    expect(hasStep(level)).toBe(false);
    expect(hasStep(step)).toBe(true);
    expect(settleText(null, hasStep(level))).toBe("n/a");
    expect(settleText(null, hasStep(step))).toBe("not settled");
    expect(settleText(1.23456, true)).toBe("1.235");
  });
});

describe("tickLabels", () => {
  it("gives every tick the decimals its spacing needs", () => {
    expect(tickLabels([0, 2.5, 5, 7.5])).toEqual(["0.0", "2.5", "5.0", "7.5"]);
    expect(tickLabels([-50, 0, 50])).toEqual(["-50", "0", "50"]);
    expect(tickLabels([0.0396, 0.0398, 0.04])).toEqual(["0.0396", "0.0398", "0.0400"]);
  });
  it("uses exponents for tiny spacings so that no digit is cut (the '00005' of issue 16)", () => {
    const l = tickLabels([0, 0.00005, 0.0001]);
    expect(l).toEqual(["0", "5e-5", "1e-4"]);
    // Neighbours always differ.
    const near = tickLabels([0.15002, 0.15004, 0.15006]);
    expect(new Set(near).size).toBe(3);
    for (const s of near) expect(Number(s)).toBeGreaterThan(0.15);
  });
  it("sizes the axis to the longest label", () => {
    expect(axisWidthPx(["0", "10"])).toBe(36);
    expect(axisWidthPx(["0.00005", "-0.00010"])).toBe(8 * 7 + 16);
    expect(axisWidthPx(null)).toBe(36);
  });
});

describe("RealTimeFactor", () => {
  it("is simulated over wall-clock seconds over its window", () => {
    const r = new RealTimeFactor(6000);
    r.add(0, 10);
    r.add(2000, 11);
    expect(Number.isNaN(r.value())).toBe(true); // less than half a window
    for (let ms = 4000; ms <= 20000; ms += 2000) r.add(ms, 10 + (ms / 1000) * 0.5);
    expect(r.value()).toBeCloseTo(0.5, 9);
    expect(rtfText(r.value(), true)).toBe("0.50× real time");
  });
  it("reads 0 while paused and starts again after a reset or a server restart", () => {
    const r = new RealTimeFactor(6000);
    for (let ms = 0; ms <= 8000; ms += 2000) r.add(ms, 3);
    expect(r.value()).toBe(0);
    r.add(10000, 0); // reset
    expect(Number.isNaN(r.value())).toBe(true);
    for (let ms = 12000; ms <= 16000; ms += 2000) r.add(ms, (ms - 10000) / 1000);
    expect(r.value()).toBeCloseTo(1, 9);
    r.add(1000, 1); // a restarted server: its uptime went back
    expect(Number.isNaN(r.value())).toBe(true);
    expect(rtfText(NaN, true)).toBe("× real time –");
    expect(rtfText(1, false)).toBe("0× real time");
  });
});

describe("healthBadge", () => {
  const base = { missedDeadlines: 0, missedRecent: 0, maxLagS: 0, dropped: 0, droppedRecent: 0, fault: null, recentS: 30 };
  it("is healthy with nothing late", () => {
    expect(healthBadge(base)).toMatchObject({ level: "ok", text: "healthy" });
  });
  it("warns while deadlines are being missed, with the count", () => {
    const b = healthBadge({ ...base, missedDeadlines: 499, missedRecent: 3, maxLagS: 0.042 });
    expect(b.level).toBe("warn");
    expect(b.text).toBe("⚠ 499 deadlines missed (+3 in 30 s)");
    expect(b.title).toMatch(/42 ms/);
  });
  it("warns for dropped batches and keeps earlier trouble once it is over", () => {
    expect(healthBadge({ ...base, dropped: 1, droppedRecent: 1 }).text).toBe("⚠ 1 batch dropped (+1 in 30 s)");
    expect(healthBadge({ ...base, missedDeadlines: 1, dropped: 2 })).toMatchObject({ level: "ok", text: "healthy · 1 deadline missed, 2 batches dropped earlier" });
  });
  it("is red on a fault", () => {
    expect(healthBadge({ ...base, fault: "diverged" }).level).toBe("bad");
  });
});

describe("RecentCounter", () => {
  it("counts the rise within its window; the first reading is its own baseline", () => {
    const c = new RecentCounter(30_000);
    expect(c.add(0, 499)).toBe(0);
    expect(c.add(2000, 502)).toBe(3);
    expect(c.add(31_000, 502)).toBe(0); // the readings up to 2 s left the window... but 502 stayed
    expect(c.add(33_000, 505)).toBe(3);
    expect(c.add(40_000, 1)).toBe(0); // a restarted server
  });
});

describe("shortcutFor", () => {
  const body = { tagName: "BODY" };
  it("maps the keys", () => {
    expect(shortcutFor({ key: " " }, body)).toBe("pause");
    expect(shortcutFor({ key: "s" }, body)).toBe("step");
    expect(shortcutFor({ key: "r" }, body)).toBe("reset");
    expect(shortcutFor({ key: "f" }, body)).toBe("freeze");
    expect(shortcutFor({ key: "?" }, body)).toBe("help");
    expect(shortcutFor({ key: "Escape" }, body)).toBe("close");
    expect(shortcutFor({ key: "x" }, body)).toBe(null);
  });
  it("leaves keys to fields being typed in, modifiers and repeats", () => {
    for (const t of [{ tagName: "INPUT", type: "text" }, { tagName: "TEXTAREA" }, { tagName: "SELECT" }, { tagName: "DIV", isContentEditable: true }]) {
      expect(isTyping(t)).toBe(true);
      expect(shortcutFor({ key: "s" }, t)).toBe(null);
      expect(shortcutFor({ key: " " }, t)).toBe(null);
    }
    expect(isTyping({ tagName: "INPUT", type: "checkbox" })).toBe(false);
    expect(shortcutFor({ key: "r", ctrlKey: true }, body)).toBe(null); // reload stays the browser's
    expect(shortcutFor({ key: "f", metaKey: true }, body)).toBe(null);
    expect(shortcutFor({ key: " ", repeat: true }, body)).toBe(null);
  });
  it("leaves space to a focused button or checkbox (its own click) but still takes letters there", () => {
    expect(shortcutFor({ key: " " }, { tagName: "BUTTON" })).toBe(null);
    expect(shortcutFor({ key: " " }, { tagName: "INPUT", type: "checkbox" })).toBe(null);
    expect(shortcutFor({ key: "f" }, { tagName: "BUTTON" })).toBe("freeze");
  });
});

describe("theme", () => {
  it("follows the system until chosen, and the toggle flips what is shown", () => {
    expect(resolveTheme("system", true)).toBe("dark");
    expect(resolveTheme("system", false)).toBe("light");
    expect(resolveTheme("light", true)).toBe("light");
    expect(nextPref("system", false)).toBe("dark");
    expect(nextPref("dark", false)).toBe("system"); // back to what the system shows
    expect(nextPref("system", true)).toBe("light");
    expect(parsePref("dark")).toBe("dark");
    expect(parsePref("bogus")).toBe("system");
    expect(parsePref(null)).toBe("system");
  });
});

describe("valueAtTime", () => {
  it("interpolates an overlaid run at the cursor's run time, null outside it", () => {
    const src = { t: [0, 1, 2, 3], y: [0, 10, 20, 40] };
    expect(valueAtTime(src, 0)).toBe(0);
    expect(valueAtTime(src, 2.5)).toBe(30);
    expect(valueAtTime(src, 3)).toBe(40);
    expect(valueAtTime(src, -0.1)).toBe(null);
    expect(valueAtTime(src, 3.1)).toBe(null);
    expect(valueAtTime({ t: [], y: [] }, 0)).toBe(null);
    expect(valueAtTime({ t: [0, 1], y: [NaN, 1] }, 0)).toBe(null);
  });
});

describe("segmentRow", () => {
  const axis = (defined: boolean) => ({ defined, step_deg: defined ? 20 : 0, settling_2pct_s: null, settling_5pct_s: null, rise_s: null, overshoot_pct: null, steady_state_error_deg: 0, iae_deg_s: 0 });
  const seg = (defined: boolean) => ({
    index: 0, t_start_s: 0, t_end_s: 5, target_deg: [0, 0, 0] as [number, number, number], settling_2pct_s: null, settling_5pct_s: null,
    max_overshoot_pct: 4.29e-12, axes: { roll: axis(false), pitch: axis(defined), yaw: axis(false) }, geodesic_iae_deg_s: 1.9e-12,
    final_error_deg: 0, control_energy_N2m2s: 0, peak_torque_Nm: 6.67e-15, saturated_share: 0, contact_share: 0, samples: 5000,
  });
  it("reads segment 0 (no step) as n/a and a tiny overshoot as 0.0, the same for the live table and experiments", () => {
    expect(segmentRow(seg(false) as never, "0")).toEqual(["0", "(0, 0, 0)", "n/a", "n/a", "0.0", "0.00", "0.0"]);
    expect(segmentRow(seg(true) as never, "1").slice(2, 4)).toEqual(["not settled", "not settled"]);
  });
});
