// Browser performance of the dashboard against the real server streaming at 1 kHz: frames per
// second with the default 30 s window and every plot on, and the latency from a setpoint
// change (Enter in the θ field) to the new setpoint drawn in the attitude plot.
//
//   node tests/web/perf.mjs [path/to/auvtune]      (AUVTUNE_BIN works too)

import { artifactsDir, launchBrowser, startServer, sleep, until } from "./lib.mjs";
import { join } from "node:path";

const MEASURE_S = Number(process.env.PERF_SECONDS || 10);
const server = await startServer(["--stream-rate", "1000"]);
const browser = await launchBrowser();
try {
  const page = await browser.context.newPage();
  // Tall enough that every plot is on screen (plots scrolled away are not drawn): seven since Θ̂ is split in two.
  await page.setViewportSize({ width: 1600, height: Number(process.env.PERF_HEIGHT || 1750) });
  await page.goto(server.url + "/");
  await until(() => page.evaluate(() => window.auvtune.tm.ring.length > 25000), 40000, 250);
  // Warm: the window is full (30 s at 1 kHz = 30,000 samples per series).
  const fps = await page.evaluate(async (seconds) => {
    const a = window.auvtune;
    const gaps = [];
    let frames = 0;
    let last = performance.now();
    const renders0 = a.board.renders;
    const view0 = a.view.renders;
    const samples0 = a.tm.samples;
    let longest = 0;
    const obs = new PerformanceObserver((l) => {
      for (const e of l.getEntries()) longest = Math.max(longest, e.duration);
    });
    try {
      obs.observe({ type: "longtask", buffered: false });
    } catch {
      /* not supported */
    }
    const t0 = performance.now();
    await new Promise((done) => {
      const tick = (now) => {
        frames++;
        gaps.push(now - last);
        last = now;
        if (now - t0 < seconds * 1000) requestAnimationFrame(tick);
        else done();
      };
      requestAnimationFrame(tick);
    });
    obs.disconnect();
    const dt = (performance.now() - t0) / 1000;
    gaps.sort((x, y) => x - y);
    const points = a.plots().reduce((s, p) => s + p.points * (p.series - 1), 0);
    const onScreen = a.board.plots.filter((p) => p.onScreen && p.visible).length;
    return {
      fps: frames / dt,
      frame_p50_ms: gaps[Math.floor(gaps.length * 0.5)],
      frame_p99_ms: gaps[Math.floor(gaps.length * 0.99)],
      frame_max_ms: gaps[gaps.length - 1],
      plot_redraws_per_s: (a.board.renders - renders0) / dt,
      view_renders_per_s: (a.view.renders - view0) / dt,
      samples_per_s: (a.tm.samples - samples0) / dt,
      samples_in_ring: a.tm.ring.length,
      points_drawn_per_redraw: points,
      plots_on_screen: onScreen,
      plot_prepare_ms: a.board.lastRenderMs,
      longest_task_ms: longest,
      heap_mb: performance.memory ? performance.memory.usedJSHeapSize / 1e6 : null,
    };
  }, MEASURE_S);

  // Setpoint → plot latency: Enter in the θ field, until the attitude plot's θd ends there.
  const lat = [];
  for (let k = 0; k < 12; k++) {
    const target = k % 2 ? 10 : 25;
    const ms = await page.evaluate(
      (target) =>
        new Promise((resolve) => {
          const a = window.auvtune;
          const input = document.getElementById("sp-theta_deg");
          input.focus();
          input.value = String(target);
          input.dispatchEvent(new Event("input", { bubbles: true }));
          const t0 = performance.now();
          input.dispatchEvent(new KeyboardEvent("keydown", { key: "Enter", bubbles: true }));
          const check = (now) => {
            const v = a.seriesLast("attitude", "θd");
            if (v !== null && Math.abs(v - target) < 1e-3) {
              a.offFrame(check);
              input.blur();
              resolve(performance.now() - t0);
            } else if (now - t0 > 3000) {
              a.offFrame(check);
              resolve(Infinity);
            }
          };
          a.onFrame(check);
        }),
      target,
    );
    lat.push(ms);
    await sleep(400);
  }
  const sorted = [...lat].sort((x, y) => x - y);
  await page.screenshot({ path: join(artifactsDir(), "perf.png") });
  const health = await (await fetch(server.url + "/api/health")).json();
  const round = (o) => Object.fromEntries(Object.entries(o).map(([k, v]) => [k, typeof v === "number" ? Math.round(v * 10) / 10 : v]));
  console.log("auvtune dashboard performance (headless Chromium, stream 1000 Hz, window 30 s, all plots on)");
  console.log(JSON.stringify(round(fps), null, 1));
  console.log(`setpoint Enter -> θd drawn in the plot: median ${sorted[6].toFixed(1)} ms, max ${sorted[11].toFixed(1)} ms over 12 (${lat.map((x) => x.toFixed(0)).join(", ")})`);
  console.log(`server: missed_deadlines ${health.sim.missed_deadlines}, max_lag_s ${health.sim.max_lag_s.toFixed(4)}`);
} finally {
  await browser.close();
  await server.stop();
}
