// End-to-end test of the dashboard's layout and polish (issue 16, the first screen and item 6) in
// Debian's Chromium against the real server: the Tune column on the first screen at 1280x800, a
// 414 px phone without horizontal scrolling, the keyboard shortcuts (checked against the server's
// state over REST), the dark theme, the axes' labels, the health badge on a provoked deadline
// miss, PNG export, the overlaid run in the cursor readout, and the small defects of item 6.
// Prints one line per check and "N passed, N failed"; screenshots go to build/web-artifacts/.
//
//   node tests/web/e2e_layout.mjs [path/to/auvtune]      (AUVTUNE_BIN works too)

import { readFileSync } from "node:fs";
import { join } from "node:path";
import { artifactsDir, assert, checks, launchBrowser, rest, sleep, startServer, until } from "./lib.mjs";

const started = Date.now();
const shots = artifactsDir();
const { counts, check } = checks();

const server = await startServer();
const browser = await launchBrowser();
const base = server.url;
const pageErrors = [];
const state = async () => (await rest(base, "GET", "/api/state")).json;
const health = async () => (await rest(base, "GET", "/api/health")).json;

async function openPage(width, height, colorScheme = "light") {
  const page = await browser.context.newPage();
  page.on("pageerror", (e) => pageErrors.push(e.message));
  await page.emulateMedia({ colorScheme });
  await page.setViewportSize({ width, height });
  await page.goto(base + "/");
  await page.waitForFunction(() => document.getElementById("conn")?.classList.contains("open"), null, { timeout: 10000 });
  return page;
}

/** Every element matching `selector` that is displayed, with its bounding box in the viewport. */
const boxes = (page, selector) =>
  page.evaluate((sel) => [...document.querySelectorAll(sel)].filter((e) => e.offsetParent !== null).map((e) => {
    const r = e.getBoundingClientRect();
    return { id: e.id, left: r.left, top: r.top, right: r.right, bottom: r.bottom };
  }), selector);

function allInside(list, w, h, what) {
  assert(list.length > 0, `no ${what} on the page`);
  const out = list.filter((b) => b.left < 0 || b.top < 0 || b.right > w || b.bottom > h);
  assert(out.length === 0, `${what} outside the ${w}x${h} viewport: ${JSON.stringify(out.slice(0, 3))}`);
}

try {
  await check("at 1280x800 the active controller's gains, the setpoint and the run controls are on the first screen", async () => {
    const page = await openPage(1280, 800);
    await sleep(1500);
    // Every input of the PID panel, before any scrolling.
    const pid = await boxes(page, "#gains-pid input.num, #gains-pid select, #apply-pid");
    assert(pid.length === 13 + 1, `PID gains inputs: ${pid.length}`);
    allInside(pid, 1280, 800, "PID gain inputs");
    allInside(await boxes(page, "#setpoint-panel input.num, #pause, #step, #reset, #ctrl-pid, #ctrl-adaptive"), 1280, 800, "setpoint and run controls");
    // The tune column is beside the plots, not above them.
    const [tune] = await boxes(page, "#tune-col");
    const [plots] = await boxes(page, "#plots-col");
    assert(tune.right <= plots.left && plots.top < 100, `tune ${JSON.stringify(tune)} plots ${JSON.stringify(plots)}`);
    await page.screenshot({ path: join(shots, "layout-1280x800-light.png") });
    // The adaptive controller's panel (24 numbers) fits too once it runs.
    await rest(base, "PUT", "/api/controller", { controller: "adaptive" });
    await page.waitForFunction(() => !document.getElementById("gains-adaptive").classList.contains("hidden"), null, { timeout: 10000 });
    const ad = await boxes(page, "#gains-adaptive input.num, #gains-adaptive select, #apply-adaptive");
    assert(ad.length === 24 + 1 + 1, `adaptive gains inputs: ${ad.length}`);
    allInside(ad, 1280, 800, "adaptive gain inputs");
    assert((await boxes(page, "#gains-pid input.num")).length === 0, "the PID panel still shows beside the adaptive one");
    await page.screenshot({ path: join(shots, "layout-1280x800-adaptive.png") });
    await rest(base, "PUT", "/api/controller", { controller: "pid" });
    await page.waitForFunction(() => !document.getElementById("gains-pid").classList.contains("hidden"), null, { timeout: 10000 });
    // The readout line keeps ψd (it wraps rather than cutting the last values off).
    const ro = await page.evaluate(() => {
      const el = document.querySelector('section[data-plot="attitude"] .readout');
      return { text: el.textContent, sh: el.scrollHeight, ch: el.clientHeight, sw: el.scrollWidth, cw: el.clientWidth };
    });
    assert(/ψd\u00a0-?\d/.test(ro.text), `readout: ${ro.text}`);
    assert(ro.sh <= ro.ch && ro.sw <= ro.cw, `the readout overflows its box: ${JSON.stringify(ro)}`);
    await page.close();
  });

  await check("at 414x896 nothing scrolls sideways and the tuning controls come first", async () => {
    for (const scheme of ["light", "dark"]) {
      const page = await openPage(414, 896, scheme);
      await sleep(1500);
      const w = await page.evaluate(() => document.documentElement.scrollWidth);
      assert(w <= 414, `${scheme}: scrollWidth ${w}`);
      const [tune] = await boxes(page, "#tune-col");
      const [plots] = await boxes(page, "#plots-col");
      assert(tune.bottom <= plots.top, `${scheme}: the tune column is not above the plots`);
      const gains = await boxes(page, "#gains-pid input.num");
      assert(gains.every((b) => b.right <= 414), `${scheme}: a gain input sticks out: ${JSON.stringify(gains.find((b) => b.right > 414))}`);
      await page.screenshot({ path: join(shots, `layout-414x896-${scheme}.png`) });
      await page.screenshot({ path: join(shots, `layout-414x896-${scheme}-full.png`), fullPage: true });
      await page.close();
    }
  });

  const page = await openPage(1600, 1000);

  await check("keyboard: space pauses and resumes, s steps, f freezes, ? shows the help; not while typing", async () => {
    await page.locator("h1").click(); // focus on the page, not on a control
    const running = async () => (await state()).status.running;
    assert(await running(), "not running at the start");
    await page.keyboard.press(" ");
    assert(await until(async () => !(await running()), 10000), "space did not pause (GET /api/state)");
    // The page learns of the pause from the server's event, which enables its Step button.
    await page.waitForFunction(() => !document.getElementById("step").disabled, null, { timeout: 10000 });
    const t1 = (await state()).sample.t;
    await page.keyboard.press("s"); // 10 control periods (the Step field)
    assert(await until(async () => Math.abs((await state()).sample.t - (t1 + 0.01)) < 1.5e-3, 10000), `s: t ${t1} → ${(await state()).sample.t}`);
    await page.keyboard.press(" ");
    assert(await until(running, 10000), "space did not resume");
    // Typing in a field: the keys are the field's.
    await page.click("#sp-psi_deg");
    await page.keyboard.type(" s");
    await sleep(300);
    assert(await running(), "space in a text field paused the simulation");
    assert((await page.inputValue("#sp-psi_deg")).includes(" s"), `the field did not get the keys: "${await page.inputValue("#sp-psi_deg")}"`);
    await page.press("#sp-psi_deg", "Escape");
    await page.locator("h1").click();
    await page.keyboard.press("f");
    assert(await page.evaluate(() => window.auvtune.board.frozen !== null), "f did not freeze the plots");
    await page.keyboard.press("f");
    assert(await page.evaluate(() => window.auvtune.board.frozen === null), "f did not resume the plots");
    await page.keyboard.press("?");
    assert(await page.isVisible("#help"), "? did not show the help");
    assert(/space/i.test(await page.textContent("#help")), "the help does not list space");
    await page.screenshot({ path: join(shots, "layout-help.png") });
    await page.keyboard.press("Escape");
    assert(!(await page.isVisible("#help")), "Escape did not close the help");
  });

  await check("the theme follows the system setting and the toggle switches it", async () => {
    const bg = () => page.evaluate(() => getComputedStyle(document.documentElement).backgroundColor);
    const light = await bg();
    assert(light === "rgb(245, 246, 248)", `light background ${light}`);
    await page.click("#theme-toggle");
    assert(await page.evaluate(() => document.documentElement.dataset.theme) === "dark", "the toggle did not switch to dark");
    const dark = await bg();
    assert(dark !== light && dark === "rgb(17, 21, 28)", `dark background ${dark}`);
    await sleep(1200);
    await page.screenshot({ path: join(shots, "layout-1600x1000-dark.png") });
    await page.click("#theme-toggle");
    assert(await bg() === light, "the toggle did not switch back");
    // A system in dark mode gives the dark theme without touching the toggle.
    const p2 = await openPage(1280, 800, "dark");
    assert(await p2.evaluate(() => document.documentElement.dataset.theme) === "dark", "a dark system did not give the dark theme");
    await sleep(1500);
    await p2.screenshot({ path: join(shots, "layout-1280x800-dark.png") });
    await p2.close();
  });

  await check("every plot's x axis says t [s], and Θ̂ has one unit per plot", async () => {
    const axes = await page.evaluate(() => window.auvtune.axes());
    assert(axes.length >= 8, `${axes.length} plots`);
    for (const a of axes) assert(a.x === "t [s]", `${a.key}: x axis label "${a.x}"`);
    const plots = await page.evaluate(() => window.auvtune.plots());
    const th = plots.find((p) => p.key === "theta_hat");
    const ta = plots.find((p) => p.key === "theta_hat_a");
    assert(JSON.stringify(th.labels) === JSON.stringify(["Îxx", "Îyy", "Îzz"]), `Î: ${th.labels}`);
    assert(JSON.stringify(ta.labels) === JSON.stringify(["âp", "âq", "âr"]), `â: ${ta.labels}`);
    assert(axes.find((a) => a.key === "theta_hat").unit === "kg m²" && axes.find((a) => a.key === "theta_hat_a").unit === "N m s²", "units");
    await page.screenshot({ path: join(shots, "layout-1600x1000-light.png") });
  });

  await check("a plot exports as a PNG of the size drawn", async () => {
    const [download] = await Promise.all([page.waitForEvent("download", { timeout: 10000 }), page.click('button[data-png="attitude"]')]);
    assert(/^auvtune-attitude-[\d.]+-[\d.]+\.png$/.test(download.suggestedFilename()), download.suggestedFilename());
    const png = readFileSync(await download.path());
    assert(png.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])), "not a PNG");
    const w = png.readUInt32BE(16);
    const h = png.readUInt32BE(20);
    const drawn = await page.evaluate(() => { const u = window.auvtune.board.plots[0].u; return { w: u.ctx.canvas.width, h: u.ctx.canvas.height }; });
    assert(w === drawn.w && h > drawn.h, `PNG ${w}x${h}, canvas ${drawn.w}x${drawn.h}`);
  });

  // Each check below needs the simulation running, whatever an earlier one left.
  const resume = () => rest(base, "POST", "/api/sim/resume", {});

  await check("the health badge warns when the server misses a deadline (the server stopped for 1.5 s)", async () => {
    await resume();
    await page.waitForFunction(() => document.getElementById("health").textContent !== "–", null, { timeout: 10000 });
    const before = (await health()).sim.missed_deadlines;
    process.kill(server.proc.pid, "SIGSTOP");
    await sleep(1500);
    process.kill(server.proc.pid, "SIGCONT");
    assert(await until(async () => (await health()).sim.missed_deadlines > before, 10000), "the server counted no missed deadline");
    const n = (await health()).sim.missed_deadlines;
    await page.waitForFunction(() => document.getElementById("health").classList.contains("warn"), null, { timeout: 6000 });
    const text = await page.textContent("#health");
    const shown = Number(/(\d+) deadlines? missed/.exec(text)?.[1]);
    assert(shown >= n, `badge "${text}", server ${n}`);
    await page.locator("header#top").screenshot({ path: join(shots, "layout-header-warn.png") });
    // The developer figures are out of the header, in its details.
    assert(!(await page.isVisible("#perf-info")), "ms/frame still shows in the header");
    await page.click("#dev-info summary");
    assert(/ms\/frame/.test(await page.textContent("#perf-info")) && (await page.isVisible("#perf-info")), "details do not show the figures");
    await page.click("#dev-info summary");
  });

  await check("after a setpoint the schedule editor shows the one row running; its validation lists every error, never NaN", async () => {
    await resume();
    await page.fill("#sp-theta_deg", "12");
    await page.press("#sp-theta_deg", "Enter");
    // (A schedule's end may already have made it one row: wait for the row of this setpoint.)
    const shows12 = () => document.querySelectorAll("#schedule-table tbody tr").length === 1 && document.querySelector('#schedule-table input[data-key="theta_deg"]').value === "12";
    const ok = await page.waitForFunction(shows12, null, { timeout: 10000 }).then(() => true, () => false);
    const row = await page.evaluate(() => [...document.querySelectorAll("#schedule-table tbody input")].map((i) => i.value));
    assert(ok, `the editor shows ${row}`);
    assert(/Running: 1 row/.test(await page.textContent("#schedule-live")), "the running line");
    await page.click("#preset-table4");
    await page.locator("#schedule-panel").scrollIntoViewIfNeeded();
    // All ten rows without scrolling the table.
    const wrap = await page.evaluate(() => { const w = document.querySelector("#schedule-panel .table-wrap"); return { sh: w.scrollHeight, ch: w.clientHeight, rows: w.querySelectorAll("tbody tr").length }; });
    assert(wrap.rows === 10 && wrap.sh <= wrap.ch, `schedule table ${JSON.stringify(wrap)}`);
    await page.fill('#schedule-table tbody tr:nth-child(2) input[data-key="u"]', "abc");
    await page.fill('#schedule-table tbody tr:nth-child(4) input[data-key="t"]', "3");
    await page.click("#schedule-apply");
    const err = await page.locator("#schedule-panel .error-line.shown").textContent();
    assert(/schedule\[1\]\.u = "abc" is not a number/.test(err) && /schedule\[3\]\.t = 3 is not after/.test(err), `errors: ${err}`);
    assert(!/NaN/.test(err), `NaN in: ${err}`);
    assert(await page.locator("#schedule-table input.invalid").count() === 2, "not both cells marked");
    await page.locator("#schedule-panel").screenshot({ path: join(shots, "layout-schedule-errors.png") });
    assert((await rest(base, "GET", "/api/config")).json.live.schedule.length === 1, "the invalid schedule was sent");
    await page.click("#schedule-from-live");
    await page.evaluate(() => window.scrollTo(0, 0));
  });

  await check("the cursor readout shows an overlaid run's value at the same t", async () => {
    await resume();
    await page.waitForFunction(() => document.querySelectorAll("#runs-list li[data-run]").length >= 1, null, { timeout: 10000 });
    await page.locator("#runs-list li[data-run] input[type=checkbox]").first().check();
    const id = await page.locator("#runs-list li[data-run]").first().getAttribute("data-run");
    await page.waitForFunction((n) => window.auvtune.plots()[0].labels.length + 3 <= window.auvtune.board.plots[0].u.series.length - 1, null, { timeout: 10000 });
    // Half a second into the running run, where the overlaid one (aligned on its start) has
    // samples; the plot back on screen (checking the box scrolled the runs list into view).
    await page.evaluate(() => window.scrollTo(0, 0));
    const at = await page.evaluate(() => {
      const b = window.auvtune.board;
      const u = b.plots[0].u;
      const t = Math.min(b.tm.current.t0 + 0.5, b.xMax);
      const r = u.over.getBoundingClientRect();
      return { x: r.left + u.valToPos(t, "x"), y: r.top + r.height / 2 };
    });
    await page.mouse.move(at.x, at.y);
    const text = await until(async () => { const s = await page.evaluate(() => window.auvtune.readout("attitude")); return s?.startsWith("cursor") && s.includes(`φ#${id}`) ? s : null; }, 10000);
    assert(text, `readout: ${await page.evaluate(() => window.auvtune.readout("attitude"))}`);
    assert(/φ#\d+\u00a0-?\d+\.\d{2}/.test(text), `no value for the overlay in: ${text}`);
    await page.mouse.move(5, 5);
  });

  await check("r resets; at 1600x1000 the finished-segments table keeps its peak τ column inside the panel; segment 0 reads n/a", async () => {
    await resume();
    await rest(base, "PUT", "/api/sim/speed", { speed: 5 });
    const tBefore = (await state()).sample.t;
    await page.locator("h1").click();
    await page.keyboard.press("r"); // the reset shortcut: the scenario starts again
    assert(await until(async () => (await state()).sample.t < Math.min(5, tBefore), 10000), "r did not reset (GET /api/state)");
    await page.waitForFunction(() => window.auvtune.tm.finishedSegments.some((s) => s.index === 0), null, { timeout: 20000 });
    await rest(base, "PUT", "/api/sim/speed", { speed: 1 });
    // The widest rows there are (synthetic, pushed into the page's list): settled on neither
    // band, a long target, big numbers.
    await page.evaluate(() => {
      const tm = window.auvtune.tm;
      const last = tm.finishedSegments.at(-1);
      const axes = Object.fromEntries(Object.entries(last.axes).map(([k, a]) => [k, { ...a, defined: true }]));
      const wide = { ...last, axes, t_start_s: 12345.6, target_deg: [-180, -90, -180], settling_2pct_s: null, settling_5pct_s: null,
        max_overshoot_pct: 123.4, geodesic_iae_deg_s: 12345.67, peak_torque_Nm: 123.4 };
      for (let i = 0; i < 6; i++) tm.finishedSegments.push({ ...wide, index: 90 + i });
    });
    await sleep(600);
    const fit = await page.evaluate(() => {
      const panel = document.getElementById("metrics-panel").getBoundingClientRect();
      const ths = [...document.querySelectorAll("#segments-table th")];
      const last = ths.at(-1).getBoundingClientRect();
      return { text: ths.at(-1).textContent, right: last.right, panel: panel.right };
    });
    assert(fit.text === "peak τ" && fit.right <= fit.panel, JSON.stringify(fit));
    const seg0 = await page.evaluate(() => [...document.querySelectorAll("#segments-table tbody tr")].map((tr) => [...tr.cells].map((c) => c.textContent)).find((c) => c[0].startsWith("0 ")));
    assert(seg0 && seg0[2] === "n/a" && seg0[3] === "n/a", `segment 0: ${seg0}`);
    assert(!seg0.some((c) => /e-\d/.test(c)), `an exponent in segment 0: ${seg0}`);
    await page.locator("#side").screenshot({ path: join(shots, "layout-side-metrics.png") });
  });

  await check("no script errors on any page", async () => {
    assert(pageErrors.length === 0, pageErrors.join(" | "));
  });
} catch (e) {
  counts.failed++;
  console.log(`not ok - setup: ${e.stack ?? e}`);
} finally {
  await browser.close();
  await server.stop();
}

console.log(`${counts.passed} passed, ${counts.failed} failed (${((Date.now() - started) / 1000).toFixed(1)} s)`);
process.exit(counts.failed ? 1 : 0);
