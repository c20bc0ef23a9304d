// End-to-end test of the dashboard in a real browser (Debian's Chromium via playwright-core)
// against the real server serving web/dist. Prints one line per check and a closing
// "N passed, N failed"; screenshots go to build/web-artifacts/ (or $AUVTUNE_WEB_ARTIFACTS).
//
//   node tests/web/e2e.mjs [path/to/auvtune]      (AUVTUNE_BIN works too)

import { readFileSync } from "node:fs";
import { join } from "node:path";
import { artifactsDir, assert, checks, launchBrowser, rest, sleep, startServer, until } from "./lib.mjs";

const started = Date.now();
const shots = artifactsDir();
const { counts, check } = checks();

const server = await startServer();
const browser = await launchBrowser();
const base = server.url;
const cspViolations = [];
const pageErrors = [];

async function openPage() {
  const page = await browser.context.newPage();
  page.on("console", (m) => {
    if (/Content[- ]Security[- ]Policy|Refused to/i.test(m.text())) cspViolations.push(m.text());
  });
  page.on("pageerror", (e) => pageErrors.push(e.message));
  await page.setViewportSize({ width: 1600, height: 1750 }); // every plot on screen (seven with Θ̂ split in two; the Tune column beside them)
  await page.addInitScript(() => {
    document.addEventListener("securitypolicyviolation", (e) => console.error(`Refused to ${e.violatedDirective}: ${e.blockedURI}`));
  });
  await page.goto(base + "/");
  await page.waitForFunction(() => document.getElementById("conn")?.classList.contains("open"), null, { timeout: 10000 });
  return page;
}

const ui = (page, fn, arg) => page.evaluate(fn, arg);
const latest = (page, col) => ui(page, (c) => { const tm = window.auvtune.tm; return tm.ring.length ? tm.ring.valueAt(tm.col(c), tm.ring.length - 1) : NaN; }, col);
const config = async () => (await rest(base, "GET", "/api/config")).json;
const state = async () => (await rest(base, "GET", "/api/state")).json;

try {
  const page = await openPage();
  let page2;

  await check("the page loads under the server's CSP with no violations and no script errors", async () => {
    const res = await fetch(base + "/");
    const csp = res.headers.get("content-security-policy") ?? "";
    assert(/script-src 'self'/.test(csp) && /style-src 'self'/.test(csp), `CSP header: ${csp}`);
    await sleep(2500);
    await page.screenshot({ path: join(shots, "01-initial.png"), fullPage: true });
    assert(cspViolations.length === 0, `CSP violations: ${cspViolations.join(" | ")}`);
    assert(pageErrors.length === 0, `page errors: ${pageErrors.join(" | ")}`);
  });

  await check("every plot receives samples and its time advances", async () => {
    const a = await ui(page, () => window.auvtune.plots());
    await sleep(1000);
    const b = await ui(page, () => window.auvtune.plots());
    // The thrust plot means nothing with the paper's torque box: hidden until the thrusters are on.
    assert(b.find((p) => p.key === "thrust")?.shown === false, "the thrust plot shows with the torque box");
    for (let i = 0; i < a.length; i++) {
      if (!b[i].shown) continue;
      assert(b[i].points > 100, `${b[i].key}: ${b[i].points} points`);
      assert(b[i].xMax - a[i].xMax > 0.5, `${b[i].key}: time went from ${a[i].xMax} to ${b[i].xMax}`);
    }
    const s = await state();
    const tPage = await ui(page, () => window.auvtune.tm.ring.lastT);
    assert(Math.abs(s.sample.t - tPage) < 0.5, `page at t = ${tPage}, server at ${s.sample.t}`);
    const seqGaps = await ui(page, () => window.auvtune.tm.gaps);
    assert(seqGaps === 0, `${seqGaps} batches missing`);
  });

  await check("no gaps or duplicates: sample times strictly increase at the stream period", async () => {
    const r = await ui(page, () => {
      const ring = window.auvtune.tm.ring;
      let bad = 0;
      let maxGap = 0;
      for (let i = 1; i < ring.length; i++) {
        const d = ring.tAt(i) - ring.tAt(i - 1);
        if (!(d > 0)) bad++;
        maxGap = Math.max(maxGap, d);
      }
      return { n: ring.length, bad, maxGap };
    });
    assert(r.n > 2000 && r.bad === 0 && r.maxGap < 0.0015, JSON.stringify(r));
  });

  await check("dragging the θ slider moves the streamed θ toward it within 2 s (page and GET /api/state)", async () => {
    const slider = page.locator("#sp-theta_deg-slider");
    const box = await slider.boundingBox();
    const xAt = (v) => box.x + 8 + ((v + 90) / 180) * (box.width - 16);
    const y = box.y + box.height / 2;
    const before = await latest(page, "theta");
    const current = Number(await slider.inputValue());
    await page.mouse.move(xAt(current), y);
    await page.mouse.down();
    await page.mouse.move(xAt(30), y, { steps: 6 });
    await page.mouse.up();
    const target = Number(await slider.inputValue());
    assert(Math.abs(target - 30) <= 3, `the slider ended at ${target}`);
    const t0 = Date.now();
    const reached = await until(async () => {
      const th = await latest(page, "theta");
      return Math.abs(th - target) < 0.5 * Math.abs(before - target) ? th : null;
    }, 2000);
    assert(reached !== null, `θ ${before} → ${await latest(page, "theta")} after 2 s, target ${target}`);
    const s = await state();
    assert(Math.abs(s.sample.theta_d - target) < 1e-6, `server θd = ${s.sample.theta_d}`);
    assert(Math.abs(s.sample.theta - target) < 0.5 * Math.abs(before - target), `server θ = ${s.sample.theta}`);
    console.log(`    θ ${before.toFixed(2)} → ${reached.toFixed(2)}° toward ${target}° in ${Date.now() - t0} ms`);
    await sleep(800);
    await page.screenshot({ path: join(shots, "02-setpoint.png") });
  });

  await check("applying a new k_p shows up in GET /api/config", async () => {
    await page.fill("#gain-pid-kp-0", "75");
    await page.click("#apply-pid");
    const ok = await until(async () => (await config()).controllers.pid.kp[0] === 75, 3000);
    assert(ok, `kp = ${JSON.stringify((await config()).controllers.pid.kp)}`);
    await page.waitForFunction(() => document.getElementById("gains-status-pid").textContent.includes("applied"), null, { timeout: 10000 });
    const ack = await page.locator("#gain-pid-kp-0").locator("xpath=..").locator(".ack").textContent();
    assert(ack === "75", `acknowledged ${ack}`);
  });

  await check("a bad value shows an error next to it and changes nothing", async () => {
    const kpBefore = (await config()).controllers.pid.kp;
    await page.fill("#gain-pid-kp-1", "-5");
    await page.click("#apply-pid");
    const err = page.locator("#gains-pid .error-line.shown");
    await err.waitFor({ timeout: 10000 });
    const text = await err.textContent();
    assert(/kp\[1\] = -5 is out of range; valid: \[0, 100000\]/.test(text), `error: ${text}`);
    assert(await page.locator("#gain-pid-kp-1.invalid").count() === 1, "the field is not marked");
    // A setpoint that is not a number, and a pitch beyond ±90°.
    const psiBefore = (await state()).sample.psi_d;
    await page.fill("#sp-psi_deg", "abc");
    await page.press("#sp-psi_deg", "Enter");
    await page.fill("#sp-theta_deg", "120");
    await page.press("#sp-theta_deg", "Enter");
    const spErr = await page.textContent("#sp-theta_deg-error");
    assert(/theta_deg = 120 is out of range; valid: \[-90, 90\] deg/.test(spErr), `setpoint error: ${spErr}`);
    const psiErr = await page.textContent("#sp-psi_deg-error");
    assert(/psi_deg = "abc" is not a number/.test(psiErr), `setpoint error: ${psiErr}`);
    assert(/kp\[1\] = -5/.test(await page.textContent("#gain-pid-kp-1-error")), "no message under k_p θ");
    // One the server refuses: an unknown override key in an experiment.
    const nBefore = (await rest(base, "GET", "/api/experiments")).json.experiments.length;
    await page.fill("#exp-overrides", '{"controllers.pid.kpp": 1}');
    await page.click("#exp-launch");
    const expErr = page.locator("#experiments-panel .error-line.shown");
    await expErr.waitFor({ timeout: 10000 });
    const expText = await expErr.textContent();
    assert(/kpp/.test(expText) && /refused/.test(expText), `experiment error: ${expText}`);
    await page.locator("#gains-pid").screenshot({ path: join(shots, "03-gain-error.png") });
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(shots, "03-setpoint-error.png"), clip: await page.locator("#setpoint-panel").boundingBox() });
    await page.locator("#experiments-panel").screenshot({ path: join(shots, "03-experiment-error.png") });
    const after = await config();
    assert(JSON.stringify(after.controllers.pid.kp) === JSON.stringify(kpBefore), `kp changed to ${after.controllers.pid.kp}`);
    const s = await state();
    assert(Math.abs(s.sample.psi_d - psiBefore) < 1e-9 && Math.abs(s.sample.theta_d - 120) > 1, `setpoint changed: ${s.sample.theta_d}, ${s.sample.psi_d}`);
    assert((await rest(base, "GET", "/api/experiments")).json.experiments.length === nBefore, "an experiment was created");
    await page.click("#revert-pid");
    await page.press("#sp-psi_deg", "Escape");
    await page.press("#sp-theta_deg", "Escape");
    await page.fill("#exp-overrides", "");
  });

  await check("a second page sees the first page's change, and a field it is editing is kept", async () => {
    page2 = await openPage();
    await page2.fill("#gain-pid-kp-2", "99"); // being edited, not applied
    await page.fill("#gain-pid-kd-0", "40");
    await page.fill("#gain-pid-kp-2", "50");
    await page.click("#apply-pid");
    await page2.waitForFunction(() => document.getElementById("gain-pid-kd-0").value === "40", null, { timeout: 10000 });
    const kp2 = await page2.inputValue("#gain-pid-kp-2");
    assert(kp2 === "99", `the edited field became ${kp2}`);
    const ack = await page2.locator("#gain-pid-kp-2").locator("xpath=..").locator(".ack").textContent();
    assert(ack === "50", `page 2 shows the server's k_p ψ as ${ack}`);
    const who = await page2.textContent("#gains-status-pid");
    assert(/changed by s-/.test(who), `status: ${who}`);
    await page2.bringToFront();
    await page2.locator("#gains-pid").screenshot({ path: join(shots, "04-second-page-gains.png") });
    await page2.click("#revert-pid");
    await page.bringToFront(); // a page behind another gets no animation frames
    // and a setpoint made on page 1 shows on page 2
    await page.fill("#sp-psi_deg", "15");
    await page.press("#sp-psi_deg", "Enter");
    await page2.waitForFunction(() => document.getElementById("sp-psi_deg").value === "15", null, { timeout: 10000 });
  });

  await check("switching to the adaptive controller works (config, both pages, Θ̂ plot)", async () => {
    await page.check("#ctrl-adaptive");
    assert(await until(async () => (await config()).controller === "adaptive", 3000), "config still says pid");
    await page2.waitForFunction(() => document.getElementById("ctrl-adaptive").checked, null, { timeout: 10000 });
    await page.bringToFront();
    await page.locator('section[data-plot="theta_hat"]').scrollIntoViewIfNeeded();
    const hasTheta = await until(() => ui(page, () => window.auvtune.seriesLast("theta_hat", "Îxx") !== null), 3000);
    assert(hasTheta, "no Θ̂ in the plot");
    await page.fill("#sp-theta_deg", "-25");
    await page.press("#sp-theta_deg", "Enter");
    await sleep(2000);
    await page.screenshot({ path: join(shots, "05-adaptive.png"), fullPage: true });
  });

  await check("freeze stops the plots while the simulation runs on; resume follows again", async () => {
    const shown = () => ui(page, () => ({ x: window.auvtune.plots()[0].xMax, t: window.auvtune.tm.ring.lastT }));
    await page.click("#freeze");
    await sleep(100);
    const a = await shown();
    await sleep(700);
    const b = await shown();
    assert(a.x === b.x && b.t - a.t > 0.4, JSON.stringify({ a, b }));
    await page.click("#freeze");
    await sleep(300);
    const c = await shown();
    assert(c.x > b.x + 0.2, `the plots end at ${c.x} after resume`);
  });

  await check("dragging across a plot zooms (and freezes); double-click zooms out; the cursor reads raw values", async () => {
    const over = page.locator('[data-plot="attitude"] .u-over');
    const box = await over.boundingBox();
    await page.mouse.move(box.x + box.width * 0.5, box.y + 40);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.7, box.y + 40, { steps: 4 });
    await page.mouse.up();
    await sleep(150);
    const z = await ui(page, () => ({ span: window.auvtune.board.xMax - window.auvtune.board.xMin, frozen: !!window.auvtune.board.frozen }));
    assert(z.frozen && z.span > 3 && z.span < 9, JSON.stringify(z));
    await page.mouse.move(box.x + box.width * 0.6, box.y + 60);
    await sleep(150);
    const readout = await page.textContent('[data-plot="attitude"] .readout');
    assert(/^cursor\st\s=\s[\d.]+\ss/.test(readout), `readout: ${readout}`);
    await page.screenshot({ path: join(shots, "06-zoom.png") });
    await page.mouse.dblclick(box.x + box.width * 0.6, box.y + 60);
    await sleep(150);
    const span = await ui(page, () => window.auvtune.board.xMax - window.auvtune.board.xMin);
    assert(Math.abs(span - 30) < 0.01, `span after zoom out ${span}`);
    await page.click("#freeze"); // resume
  });

  await check("Export CSV downloads what is on screen", async () => {
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#export-csv")]);
    const m = /^auvtune-(-?[\d.]+)-(-?[\d.]+)\.csv$/.exec(download.suggestedFilename());
    assert(m, `file name ${download.suggestedFilename()}`);
    const view = { xMin: Number(m[1]), xMax: Number(m[2]) }; // the range on screen at the click
    const text = readFileSync(await download.path(), "utf8");
    const lines = text.trim().split("\n");
    assert(lines[0].startsWith("t,phi,theta,psi,phi_d,theta_d,psi_d,err_deg"), lines[0]);
    const t = lines.slice(1).map((l) => Number(l.split(",")[0]));
    assert(t.every((x, i) => i === 0 || x > t[i - 1]), "times do not increase");
    assert(t[0] >= view.xMin - 6e-3 && t.at(-1) <= view.xMax + 6e-3, `t ${t[0]}..${t.at(-1)} outside the view ${view.xMin}..${view.xMax}`);
    const span = t.at(-1) - t[0];
    assert(Math.abs(lines.length - 1 - span * 1000) < 5, `${lines.length - 1} rows over ${span} s at 1 kHz`);
  });

  await check("the schedule editor validates, then sends Table 4 (PUT /api/schedule)", async () => {
    await page.click("#preset-table4");
    const cell = page.locator('#schedule-table tbody tr:nth-child(3) input[data-key="t"]');
    await cell.fill("3"); // not after row 2 (t = 5)
    await page.click("#schedule-apply");
    const err = await page.locator("#schedule-panel .error-line.shown").textContent();
    assert(/schedule\[2\]\.t = 3 is not after the previous row/.test(err), `error: ${err}`);
    assert((await config()).live.schedule.length === 1, "the schedule changed");
    await page.click("#preset-table4");
    await page.click("#schedule-apply");
    await page.waitForFunction(() => document.getElementById("schedule-status").textContent.includes("applied"), null, { timeout: 10000 });
    const live = (await config()).live;
    assert(live.schedule.length === 10 && live.schedule[6].theta_deg === 60, JSON.stringify(live.schedule[6]));
  });

  await check("a finished run is kept and can be overlaid on the plots", async () => {
    await page.waitForFunction(() => document.querySelectorAll("#runs-list li[data-run]").length >= 1, null, { timeout: 10000 });
    const before = await ui(page, () => window.auvtune.plots().find((p) => p.key === "attitude").series);
    await page.locator("#runs-list li[data-run] input[type=checkbox]").first().check();
    const after = await ui(page, () => window.auvtune.plots().find((p) => p.key === "attitude").series);
    assert(after === before + 3, `attitude series ${before} → ${after}`);
    await sleep(5500); // into Table 4's first step
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(shots, "07-overlay.png") });
  });

  await check("pause, single step and resume", async () => {
    await page.click("#pause");
    await page.waitForFunction(() => document.getElementById("sim-run").textContent === "paused", null, { timeout: 10000 });
    const t1 = (await state()).sample.t;
    await sleep(300);
    const t2 = (await state()).sample.t;
    assert(t1 === t2, `time moved while paused: ${t1} → ${t2}`);
    await page.fill("#step-n", "10");
    await page.click("#step");
    assert(await until(async () => Math.abs((await state()).sample.t - (t2 + 0.01)) < 1.5e-3, 2000), `after a step t = ${(await state()).sample.t}`);
    await page.click("#pause"); // now "Resume"
    await page.waitForFunction(() => document.getElementById("sim-run").textContent === "running", null, { timeout: 10000 });
  });

  await check("a dropped connection reconnects by itself and resynchronises from hello", async () => {
    const n0 = await ui(page, () => window.auvtune.tm.samples);
    await ui(page, () => window.auvtune.conn.drop());
    await page.waitForFunction(() => document.getElementById("conn").classList.contains("closed"), null, { timeout: 10000 });
    // meanwhile someone else changes a gain
    await rest(base, "PUT", "/api/gains/pid", { gains: { ki: [12, 10, 5] } });
    await page.waitForFunction(() => document.getElementById("conn").classList.contains("open"), null, { timeout: 5000 });
    await page.waitForFunction(() => document.getElementById("gain-pid-ki-0").value === "12", null, { timeout: 10000 });
    await sleep(500);
    const n1 = await ui(page, () => window.auvtune.tm.samples);
    assert(n1 > n0, "no samples after the reconnect");
  });

  await check("an experiment launched from the page shows its metrics when done", async () => {
    await page.selectOption("#exp-scenario", "paper-table4");
    await page.selectOption("#exp-controller", "adaptive");
    await page.click("#exp-launch");
    await page.waitForSelector("#exp-list li .exp-result table", { timeout: 20000 });
    const status = await page.textContent("#exp-list li .exp-head strong");
    assert(status === "done", `status ${status}`);
    const rows = await page.locator("#exp-list li .exp-result tbody tr").count();
    assert(rows === 10, `${rows} segment rows`);
    const id = await page.getAttribute("#exp-list li", "data-exp");
    const report = page.locator("#exp-list li .exp-result a.exp-report");
    assert(await report.getAttribute("href") === `/api/experiments/${id}/report`, `report link ${await report.getAttribute("href")}`);
    assert(await report.getAttribute("target") === "_blank", "the report does not open in a new tab");
    const [tab] = await Promise.all([browser.context.waitForEvent("page"), report.click()]);
    await tab.waitForLoadState("load", { timeout: 15000 });
    const title = await tab.title();
    assert(title.includes(`experiment ${id}`), `report title ${title}`);
    await tab.close();
    await page.bringToFront();
    await page.locator("#experiments-panel").screenshot({ path: join(shots, "08-experiment.png") });
  });

  await check("Snapshot shows the live scene at 1280x720 with its time and a download name; a refusal shows an error", async () => {
    await page.selectOption("#snap-camera", "side");
    const tPage = await ui(page, () => window.auvtune.tm.ring.lastT);
    await page.click("#snap-take");
    await page.waitForFunction(() => document.getElementById("snap-img").naturalWidth > 0, null, { timeout: 5000 });
    const img = await ui(page, () => {
      const i = document.getElementById("snap-img");
      return { w: i.naturalWidth, h: i.naturalHeight, src: i.src.slice(0, 22), name: document.getElementById("snap-download").download, caption: document.getElementById("snap-caption").textContent };
    });
    assert(img.w === 1280 && img.h === 720, `natural size ${img.w}x${img.h}`);
    assert(img.src === "data:image/png;base64,", `src ${img.src}`); // the CSP allows data:, not blob:
    const m = /^auvtune-snapshot-t(\d+\.\d{3})-side\.png$/.exec(img.name);
    assert(m && Math.abs(Number(m[1]) - tPage) < 2, `file name ${img.name}, page at t = ${tPage}`);
    assert(img.caption.startsWith(`t = ${m[1]} s, side camera`), `caption ${img.caption}`);
    await page.locator("#snapshot-panel").scrollIntoViewIfNeeded();
    await page.locator("#snapshot-panel").screenshot({ path: join(shots, "10-snapshot.png") });
    // A busy server (503), as the page sees it: the error line, the old picture kept.
    await page.route("**/api/snapshot", (r) => r.fulfill({ status: 503, contentType: "application/json", body: JSON.stringify({ error: { code: "busy", message: "eight pictures are queued", field: null } }) }));
    await page.click("#snap-take");
    const err = page.locator("#snapshot-panel .error-line.shown");
    await err.waitFor({ timeout: 10000 });
    assert(/busy: eight pictures are queued/.test(await err.textContent()), `error: ${await err.textContent()}`);
    assert(await page.isEnabled("#snap-take"), "the button stays disabled");
    await page.unroute("**/api/snapshot");
    await page.locator("#snapshot-panel").screenshot({ path: join(shots, "10-snapshot-busy.png") });
  });

  await check("a wall contact is highlighted in the 3D view (tank-bump at 5x)", async () => {
    await page.selectOption("#scenario", "tank-bump");
    await page.click("#reset");
    await page.selectOption("#speed", "5");
    // Faster than real time the page asks for fewer samples per simulated second.
    await page.waitForFunction(() => document.getElementById("stream-info").textContent.includes("· 200 Hz"), null, { timeout: 10000 });
    const hit = await until(() => ui(page, () => window.auvtune.tm.pose?.contact === true), 12000, 100);
    assert(hit, "no contact within 12 s");
    await sleep(300);
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(shots, "09-contact.png"), clip: await page.locator("#side").boundingBox() });
    await page.selectOption("#speed", "1");
    await page.selectOption("#scenario", "paper-table4");
    await page.click("#reset");
    assert(await until(async () => (await config()).scenario.name === "paper-table4", 3000), "not back on paper-table4");
  });

  // --- the plant beyond the paper (shared/PLANT.md): the Plant panel, measured against true
  // attitude, the thrust plot and the thrusters in 3D ------------------------------------------
  const plant = async () => (await rest(base, "GET", "/api/plant")).json;
  const plantBefore = await plant();

  await check("the Plant panel shows the server's plant; the 3D view draws the vehicle mesh", async () => {
    await page.locator("#plant-panel").scrollIntoViewIfNeeded();
    assert(!(await page.isChecked("#plant-sensors-enabled")), "sensors shown on");
    assert(await page.textContent("#plant-sensors-state") === "off", "sensors state");
    assert(await page.inputValue("#plant-actuators-model") === "torque_box", "model");
    assert(await page.inputValue("#plant-hydrostatics-r_B_m-2") === "-0.02", `r_B z ${await page.inputValue("#plant-hydrostatics-r_B_m-2")}`);
    assert(await page.locator("#plant-thrusters tbody tr").count() === plantBefore.actuators.thrusters.length, "layout rows");
    assert(/rank 5 of 6 .*cannot produce: roll moment K/.test(await page.textContent("#plant-allocation")), await page.textContent("#plant-allocation"));
    const st = await ui(page, () => window.auvtune.view.stats);
    assert(st && st.meshTriangles === 4616 && !st.meshError, `3D view: ${JSON.stringify(st)}`);
  });

  await check("sensors switched on in the Plant panel: the plots show measured φ θ ψ (and p q r) against the true ones", async () => {
    await page.fill("#plant-sensors-gyro_sigma_radps", "0.01");
    await page.fill("#plant-sensors-attitude_sigma_rad", "0.005");
    await page.check("#plant-sensors-enabled"); // applies the part as shown
    const on = await until(async () => { const s = (await plant()).sensors; return s.enabled && s.gyro_sigma_radps === 0.01 && s.attitude_sigma_rad === 0.005; }, 3000);
    assert(on, `GET /api/plant sensors: ${JSON.stringify((await plant()).sensors)}`);
    await page.waitForFunction(() => document.getElementById("plant-status-sensors").textContent.includes("applied"), null, { timeout: 10000 });
    assert(await page.textContent("#plant-sensors-state") === "on", "the part is not shown on");
    await page.locator('section[data-plot="attitude"]').scrollIntoViewIfNeeded();
    const drawn = await until(() => ui(page, () => window.auvtune.seriesLast("attitude", "θm") !== null && window.auvtune.seriesLast("rates", "qm") !== null), 3000);
    assert(drawn, `measured series: ${JSON.stringify(await ui(page, () => window.auvtune.plots().map((p) => [p.key, p.labels])))}`);
    await sleep(1200);
    // What is drawn is the measurement: θm - θ has the AHRS error's σ (0.005 rad = 0.29°).
    const d = await ui(page, () => {
      const { ring } = window.auvtune.tm;
      const tm = window.auvtune.tm;
      const a = tm.col("theta"), m = tm.col("theta_m");
      const xs = [];
      for (let i = ring.length - 1000; i < ring.length; i++) xs.push(ring.valueAt(m, i) - ring.valueAt(a, i));
      const mean = xs.reduce((s, x) => s + x, 0) / xs.length;
      return { n: xs.filter(Number.isFinite).length, sd: Math.sqrt(xs.reduce((s, x) => s + (x - mean) ** 2, 0) / xs.length) };
    });
    assert(d.n === 1000 && d.sd > 0.15 && d.sd < 0.5, `θm − θ over the last 1000 samples: ${JSON.stringify(d)}`);
    console.log(`    θm − θ: σ ${d.sd.toFixed(3)}° (σ_a 0.005 rad = 0.286°)`);
    await page.locator('section[data-plot="attitude"]').screenshot({ path: join(shots, "11-sensors-attitude.png") });
  });

  await check("thrusters switched on in the Plant panel: the thrust plot with its min/max lines, the arrows in 3D, the other page follows", async () => {
    const st0 = await ui(page, () => window.auvtune.view.stats);
    assert(st0.thrusters === 0, `thrusters drawn with the torque box: ${st0.thrusters}`);
    await page.locator("#plant-panel").scrollIntoViewIfNeeded();
    await page.selectOption("#plant-actuators-model", "thrusters"); // applies at once
    assert(await until(async () => (await plant()).actuators.model === "thrusters", 3000), "GET /api/plant: still the torque box");
    await page.waitForSelector('section[data-plot="thrust"]:not(.hidden)', { timeout: 10000 });
    await page.locator('section[data-plot="thrust"]').scrollIntoViewIfNeeded(); // plots off screen are not drawn
    const thrust = await until(async () => {
      const p = (await ui(page, () => window.auvtune.plots())).find((q) => q.key === "thrust");
      return p.shown && (await ui(page, () => window.auvtune.seriesLast("thrust", "f1"))) !== null ? p : null;
    }, 3000);
    assert(thrust, "no thrust plot");
    assert(thrust.labels.join() === "f1,f2,f3,f4,f5,f6", `thrust series ${thrust.labels}`);
    const g = thrust.guides.map((x) => `${x.y}:${x.label}`).join(" | ");
    assert(g === "50:max 50 N | -40:min -40 N", `guides ${g}`);
    const torque = (await ui(page, () => window.auvtune.plots())).find((q) => q.key === "torque");
    assert(torque.labels.includes("τach y"), `torque series ${torque.labels}`);
    // A yaw step makes the horizontal thrusters work: arrows as long as the thrust says. The
    // simulation runs at 0.25x and is paused at a moment of large thrust, for the picture.
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.selectOption("#speed", "0.25");
    const psiD = await latest(page, "psi_d");
    await page.fill("#sp-psi_deg", String(psiD > 0 ? Math.round(psiD) - 90 : Math.round(psiD) + 90)); // a 90° turn saturates
    await page.press("#sp-psi_deg", "Enter");
    const big = await until(() => ui(page, () => window.auvtune.view.stats?.arrows.some((a) => a.length > 0.1)), 4000, 20);
    await rest(base, "POST", "/api/sim/pause");
    assert(big, `no long arrow: ${JSON.stringify(await ui(page, () => window.auvtune.view.stats))}`);
    await sleep(400);
    const arrows = await ui(page, () => window.auvtune.view.stats);
    const k = arrows.arrowMPerN;
    assert(arrows.thrusters === 6 && Math.abs(k - 0.8 / 50) < 1e-9, `thrusters ${arrows.thrusters}, ${k} m/N`);
    const last = await ui(page, () => { const tm = window.auvtune.tm; return [0, 1, 2, 3, 4, 5].map((i) => tm.ring.valueAt(tm.col(`f${i + 1}`), tm.ring.length - 1)); });
    arrows.arrows.forEach((a, i) => {
      assert(Math.abs(a.thrust - last[i]) < 1e-3, `arrow ${i + 1} shows ${a.thrust} N, the stream ${last[i]} N`);
      const want = Math.abs(a.thrust) * k;
      assert(a.length === 0 ? want < 0.0041 : Math.abs(a.length - want) < 1e-6, `arrow ${i + 1}: ${a.length} m for ${a.thrust} N`);
    });
    assert(arrows.meshTriangles === 4616, "the mesh went");
    await page.locator(".view3d").screenshot({ path: join(shots, "12-thrusters-3d.png") });
    await page.locator('section[data-plot="thrust"]').scrollIntoViewIfNeeded();
    await sleep(300);
    await page.locator('section[data-plot="thrust"]').screenshot({ path: join(shots, "12-thrust-plot.png") });
    await page.locator('section[data-plot="torque"]').screenshot({ path: join(shots, "12-torque-achieved.png") });
    await page.selectOption("#speed", "1");
    await rest(base, "POST", "/api/sim/resume");
    console.log(`    arrows ${arrows.arrows.map((a) => `${a.thrust.toFixed(1)} N → ${(a.length * 100).toFixed(1)} cm`).join(", ")}`);
    // An experiment "with the live plant" carries it (the scenario's own plant otherwise).
    const known = new Set((await rest(base, "GET", "/api/experiments")).json.experiments.map((e) => e.id));
    await page.fill("#exp-overrides", "");
    await page.check("#exp-live-plant");
    await page.click("#exp-launch");
    const id = await until(async () => (await rest(base, "GET", "/api/experiments")).json.experiments.map((e) => e.id).find((x) => !known.has(x)), 3000);
    assert(id, "no experiment");
    const req = (await rest(base, "GET", `/api/experiments/${id}`)).json.request;
    assert(req.overrides["plant.actuators"]?.model === "thrusters" && req.overrides["plant.sensors"]?.enabled === true, `overrides ${JSON.stringify(req.overrides).slice(0, 300)}`);
    await rest(base, "DELETE", `/api/experiments/${id}`);
    await page.uncheck("#exp-live-plant");
    // The plant event reached the other page: its panel and plots follow.
    await page2.waitForFunction(() => document.getElementById("plant-actuators-model").value === "thrusters", null, { timeout: 10000 });
    assert(/changed by s-/.test(await page2.textContent("#plant-changed")), `page 2: ${await page2.textContent("#plant-changed")}`);
    await page.bringToFront();
  });

  await check("a bad plant value shows its message at the field and changes nothing (the page's check and the server's)", async () => {
    const before = await plant();
    await page.locator("#plant-panel").scrollIntoViewIfNeeded();
    await page.fill("#plant-sensors-gyro_sigma_radps", "-1");
    await page.press("#plant-sensors-gyro_sigma_radps", "Enter");
    const msg = await page.textContent("#plant-sensors-gyro_sigma_radps-error");
    assert(msg === "plant.sensors.gyro_sigma_radps = -1 is out of range; valid: [0, 10] rad/s", `message: ${msg}`);
    assert(await page.locator("#plant-sensors-gyro_sigma_radps.invalid").count() === 1, "the field is not marked");
    await page.fill("#plant-sensors-delay_samples", "abc");
    await page.click("#plant-apply-sensors");
    const delay = await page.textContent("#plant-sensors-delay_samples-error");
    assert(/delay_samples = "abc" is not a number/.test(delay), `message: ${delay}`);
    // One only the server checks: a pulse that ends before it starts.
    await page.click("#plant-pulse-add");
    const row = page.locator("#plant-pulses tbody tr").last();
    const start = Number(await row.locator('[data-key="t_start"]').inputValue());
    await row.locator('[data-key="t_end"]').fill(String(start - 1));
    await page.click("#plant-apply-disturbance");
    const err = page.locator("#plant-disturbance .error-line.shown");
    await err.waitFor({ timeout: 10000 });
    const text = await err.textContent();
    assert(/^refused: plant\.disturbance\.pulses\[0\]\.t_end = [\d.]+ is not after t_start/.test(text), `server's message: ${text}`);
    assert(await row.locator('[data-key="t_end"].invalid').count() === 1, "the cell is not marked");
    assert(await page.textContent("#plant-status-disturbance") === "refused by the server; nothing changed", "status");
    await page.locator("#plant-panel").screenshot({ path: join(shots, "13-plant-errors.png") });
    const after = await plant();
    assert(JSON.stringify(after) === JSON.stringify(before), `the plant changed: ${JSON.stringify(after.sensors)} ${JSON.stringify(after.disturbance)}`);
    await page.click("#plant-revert-sensors");
    await page.click("#plant-revert-disturbance");
    assert(await page.locator("#plant-pulses tbody tr").count() === 0, "the pulse row stayed after Revert");
    // Back to the paper's plant for what follows.
    await page.selectOption("#scenario", "paper-table4");
    await page.click("#reset");
    assert(await until(async () => JSON.stringify(await plant()) === JSON.stringify(plantBefore), 3000), "reset did not restore the plant");
    await page.waitForFunction(() => document.getElementById("plant-actuators-model").value === "torque_box", null, { timeout: 10000 });
  });

  await check("a running sweep's progress shows in the header (done/total, runs/s, ETA), then its end", async () => {
    const spec = {
      name: "e2e", scenario: "paper-table4", controller: "pid",
      parameters: [{ path: "controllers.pid.kp", range: { from: 40, to: 200, count: 20 } }, { path: "controllers.pid.kd", range: { from: 10, to: 60, count: 30 } }],
    };
    // 600 runs: long enough (seconds on two cores) that the page sees it running, not only done.
    const r = await rest(base, "POST", "/api/sweeps", { spec });
    assert(r.status === 202, `POST /api/sweeps: ${r.status} ${JSON.stringify(r.json)}`);
    const id = r.json.id;
    const progress = new RegExp(`^sweep ${id}: \\d+/600 runs · [\\d.]+ runs/s · ETA `);
    let seen = null;
    const end = await until(async () => {
      const text = await page.textContent("#sweep-info");
      if (progress.test(text)) seen = text;
      return text === `sweep ${id} done: 600/600 runs` ? text : null;
    }, 90000, 100);
    assert(seen, `no progress line seen (last: ${await page.textContent("#sweep-info")})`);
    assert(end, `no end: ${await page.textContent("#sweep-info")}`);
    console.log(`    ${seen}`);
  });

  await check("a tune started from the Tune panel fills its convergence plot and best gains; Apply sends them to the live simulation", async () => {
    // Small and fixed: k_p and k_d (one value for the three axes) on the first 10 s of
    // paper-table4, 20 evaluations, seed 3.
    await page.locator("#tune-panel").scrollIntoViewIfNeeded();
    await page.selectOption("#tune-controller", "pid");
    await page.check("#tune-kp-tune");
    await page.check("#tune-kd-tune");
    await page.uncheck("#tune-ki-tune");
    for (const cb of await page.locator("#tune-scenarios input").all()) await cb.setChecked((await cb.getAttribute("value")) === "paper-table4");
    await page.selectOption("#tune-objective", "settling");
    await page.fill("#tune-budget", "20");
    await page.fill("#tune-seed", "3");
    await page.fill("#tune-duration", "10");
    await page.click("#tune-start");
    const sizes = new Set();
    const end = await until(async () => {
      const v = await ui(page, () => window.auvtune.tune());
      sizes.add(v.points);
      const st = await page.textContent("#tune-status");
      // The local polish may converge before the budget: done is then under 20.
      const m = / done: (\d+)\/20 evaluations/.exec(st ?? "");
      return m && Number(m[1]) >= 10 && v.points === Number(m[1]) && v.best !== null ? v : null;
    }, 120000, 100);
    assert(end, `the tune did not end on the page: ${await page.textContent("#tune-status")} ${JSON.stringify(await ui(page, () => window.auvtune.tune()))}`);
    console.log(`    ${await page.textContent("#tune-status")}; plot sizes seen: ${[...sizes].sort((a, b) => a - b).join(", ")}`);
    const doc = (await rest(base, "GET", `/api/tunes/${end.id}`)).json;
    assert(doc.best.objective === end.best, `page best ${end.best}, server ${doc.best.objective}`);
    assert((await page.textContent("#tune-best-objective")) !== "–", "no best objective shown");
    // uPlot drew the 20 points (its canvas is not blank).
    const drawn = await ui(page, () => {
      const c = document.querySelector("#tune-plot canvas");
      if (!c) return 0;
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let ink = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 0) ink++;
      return ink;
    });
    assert(drawn > 200, `the convergence plot is empty (${drawn} painted pixels)`);
    await page.locator("#tune-panel").screenshot({ path: join(shots, "14-tune.png") });
    await page.click("#tune-apply");
    const applied = await until(async () => {
      // Gains far from the paper's, or a torque they would saturate, ask first (issue 16): yes.
      if (await page.isVisible("#gains-confirm")) await page.click("#gains-confirm-ok");
      return /^applied to the live pid at t = /.test(await page.textContent("#tune-apply-status"));
    }, 10000);
    assert(applied, `not applied: ${await page.textContent("#tune-apply-status")}`);
    const live = (await config()).controllers.pid;
    const tuned = doc.best.parameters;
    assert(JSON.stringify(live.kp) === JSON.stringify(tuned["controllers.pid.kp"]) && JSON.stringify(live.kd) === JSON.stringify(tuned["controllers.pid.kd"]),
      `live gains ${JSON.stringify(live)} are not the tuned ${JSON.stringify(tuned)}`);
    assert((await state()).controller === "pid" || (await config()).controller === "pid", "the live controller is not the tuned one");
    // The gains panel shows them too (the gains event).
    await page.waitForFunction((kp) => Number(document.getElementById("gain-pid-kp-0")?.value) === Number(kp.toPrecision(6)) || Math.abs(Number(document.getElementById("gain-pid-kp-0")?.value) / kp - 1) < 1e-3,
      tuned["controllers.pid.kp"][0], { timeout: 5000 });
    await page.locator("#tune-panel").screenshot({ path: join(shots, "14-tune-applied.png") });
    // The scenario restarted with the tuned gains: the live metrics of its first step (the one
    // step of the tune's first 10 s) show the settling time the tune found.
    // (Final once the segment has ended: while it runs, a settling time can still move.)
    const seg = await until(() => ui(page, () => window.auvtune.tm.finishedSegments.find((m) => m.index === 1) ?? null), 30000, 200);
    assert(seg && seg.settling_2pct_s !== null, `the live step did not settle with the tuned gains: ${JSON.stringify(seg)}`);
    console.log(`    live step 1 with the tuned gains: settled (2 %) ${seg.settling_2pct_s.toFixed(3)} s after the step; the tune's best ${doc.best.objective.toFixed(3)} s`);
    assert(Math.abs(seg.settling_2pct_s - doc.best.objective) < 0.05, "the live settling time is not the tuned one");
    await page.locator("#metrics-panel").screenshot({ path: join(shots, "14-tune-live-metrics.png") });
  });

  await check("the Analysis panel: Analyse fills the poles and margins and draws the pole map and the Bode plot; a gain change (another client's, the gains panel's) refreshes it; an unstable k_d shows the warning banner", async () => {
    const view = () => ui(page, () => window.auvtune.analysis());
    const settled = (pred, ms = 15000) => until(async () => { const v = await view(); return !v.busy && pred(v) ? v : null; }, ms, 100);
    const ink = (sel) => ui(page, (s) => {
      let n = 0;
      for (const c of document.querySelectorAll(s)) {
        const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
        for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
      }
      return n;
    }, sel);
    const status = () => page.textContent("#an-status");
    const banner = () => page.textContent("#an-banner");
    const before = (await config()).controllers.pid; // the tuned gains of the check above
    await page.locator("#analysis-panel").scrollIntoViewIfNeeded();
    await page.selectOption("#an-controller", "pid");
    // The default: the live state, with the setpoint it holds.
    await page.click("#an-run");
    const live = await settled((v) => v.done >= 1);
    // A PID loop has 12 eigenvalues and a complex pair takes one row: at least 6 rows, whatever
    // the gains the earlier checks left (tuned gains give four pairs here).
    assert(live && live.poles >= 6, `no analysis shown: ${JSON.stringify(await view())} ${await status()} ${await page.textContent(".analysis .error-line")}`);
    assert(/at the live state at t = /.test(await status()), `status: ${await status()}`);
    // A level trim: deterministic, whatever the live run is doing (a step can clip the command).
    await page.selectOption("#an-at", "trim");
    const tuned = await settled((v) => v.done >= live.done + 1);
    assert(tuned, "changing the operating point did not analyse again");
    console.log(`    the tuned gains: ${tuned.level}: ${await banner()}`);
    await page.locator("#analysis-panel").screenshot({ path: join(shots, "15-analysis-tuned.png") });
    // Another client sets the paper's gains: the gains event brings the analysis up to date.
    const paper = { kp: [60, 60, 45], kd: [35, 35, 25], ki: [10, 10, 5] };
    assert((await rest(base, "PUT", "/api/gains/pid", { gains: paper })).status === 200, "PUT /api/gains/pid refused");
    const trim = await settled((v) => v.done > tuned.done && JSON.stringify(v.gains?.kp) === JSON.stringify(paper.kp));
    assert(trim, `not refreshed after another client's gain change: ${JSON.stringify(await view())}`);
    assert(/pid gains set by rest:/.test(await status()), `status: ${await status()}`);
    const poleRows = await page.locator("#an-poles-table tbody tr").count();
    const marginRows = await page.locator("#an-margins-table tbody tr").count();
    assert(poleRows === trim.poles && marginRows === 3, `${poleRows} pole rows for ${trim.poles} poles, ${marginRows} margin rows`);
    assert(trim.level === "ok" && /Stable/.test(await banner()), `banner: ${await banner()}`);
    assert(trim.mapPoints >= 9, `${trim.mapPoints} points on the pole map`);
    const mapInk = await ink("#an-map"), bodeInk = await ink("#an-bode canvas");
    assert(mapInk > 300 && bodeInk > 2000, `pole map ${mapInk}, Bode ${bodeInk} painted pixels`);
    await page.locator("#analysis-panel").screenshot({ path: join(shots, "15-analysis.png") });
    // A gain change through the gains panel: the analysis follows.
    await page.fill("#gain-pid-kp-0", "80");
    await page.click("#apply-pid");
    const changed = await settled((v) => v.done > trim.done && v.gains?.kp?.[0] === 80);
    assert(changed, `not refreshed after the gain change: ${JSON.stringify(await view())}`);
    assert(/pid gains set by you/.test(await status()), `status: ${await status()}`);
    // k_d = 5000 on roll at 1 kHz: the sampled loop is unstable, and the banner says so.
    await page.fill("#gain-pid-kd-0", "5000");
    await page.click("#apply-pid");
    // 143x the paper's k_d: the page asks first (issue 16); this check sends it.
    await page.click("#gains-confirm-ok", { timeout: 10000 });
    const bad = await settled((v) => v.level === "bad");
    assert(bad && /unstable pole/.test(await banner()), `no unstable warning: ${await banner()}`);
    assert((await page.locator("#an-banner.bad").count()) === 1, "the banner is not marked bad");
    await page.locator("#analysis-panel").screenshot({ path: join(shots, "15-analysis-unstable.png") });
    // Back to the tuned gains: the verdict of the start again.
    const back = { kp: before.kp, kd: before.kd, ki: before.ki };
    assert((await rest(base, "PUT", "/api/gains/pid", { gains: back })).status === 200, "PUT /api/gains/pid refused");
    const again = await settled((v) => v.level === tuned.level && JSON.stringify(v.gains?.kd) === JSON.stringify(before.kd));
    assert(again, `not back to the tuned gains' verdict: ${await banner()}`);
  });

  await check("no CSP violation or script error over the whole run", async () => {
    assert(cspViolations.length === 0, cspViolations.join(" | "));
    assert(pageErrors.length === 0, pageErrors.join(" | "));
  });
} catch (e) {
  counts.failed++;
  console.log(`not ok - setup: ${e.stack ?? e}`);
} finally {
  await browser.close();
  await server.stop();
}
console.log(`screenshots in ${shots}; ${((Date.now() - started) / 1000).toFixed(1)} s`);
console.log(`${counts.passed} passed, ${counts.failed} failed`);
process.exit(counts.failed ? 1 : 0);
