// End-to-end test of the dashboard's tuning workflow (issue 16) in Debian's Chromium against
// the real server: Compare (against the API's numbers and `auvtune compare`'s verdict), Sweeps
// (start, cancel, run to the end, apply a best run), presets (saved, kept over a reload,
// applied, undone), the gains' confirmation, the scenario's end, the merged contact lines.
// Prints one line per check and "N passed, N failed"; screenshots to build/web-artifacts/.
//
//   node tests/web/e2e_workflow.mjs [path/to/auvtune]

import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { artifactsDir, assert, Checks, launchBrowser, rest, serverBinary, sleep, startServer, until } from "./lib.mjs";

const started = Date.now();
const shots = artifactsDir();
const checks = new Checks();
const check = (name, fn) => checks.check(name, fn);

const server = await startServer();
const browser = await launchBrowser();
const base = server.url;
const pageErrors = [];
const config = async () => (await rest(base, "GET", "/api/config")).json;

async function openPage(page) {
  await page.goto(base + "/");
  await page.waitForFunction(() => document.getElementById("conn")?.classList.contains("open"), null, { timeout: 10000 });
}

/** Waits for an experiment to end; returns its document. */
async function finished(id) {
  return until(async () => {
    const j = (await rest(base, "GET", `/api/experiments/${id}`)).json;
    return j.status !== "queued" && j.status !== "running" ? j : null;
  }, 30000, 200);
}

try {
  const page = await browser.context.newPage();
  page.on("pageerror", (e) => pageErrors.push(e.message));
  await page.setViewportSize({ width: 1600, height: 1000 });
  // Counts the contact events the server sends, beside the page's own handling of them.
  await page.addInitScript(() => {
    window.__contactEvents = 0;
    const Native = window.WebSocket;
    window.WebSocket = class extends Native {
      constructor(...a) {
        super(...a);
        this.addEventListener("message", (m) => {
          if (typeof m.data === "string" && /"event":"contact_(begin|end)"/.test(m.data)) window.__contactEvents++;
        });
      }
    };
  });
  await openPage(page);
  const ui = (fn, arg) => page.evaluate(fn, arg);

  await check("Compare: two experiments' table equals the API's metrics, and the verdict is auvtune compare's", async () => {
    const ids = [];
    for (const controller of ["pid", "adaptive"]) {
      const r = await rest(base, "POST", "/api/experiments", { scenario: "paper-table4", controller, timeseries_rate_hz: 100 });
      assert(r.status === 202, `POST /api/experiments: ${r.status} ${JSON.stringify(r.json)}`);
      ids.push(r.json.id);
    }
    const docs = await Promise.all(ids.map(finished));
    assert(docs.every((d) => d?.status === "done"), `statuses ${docs.map((d) => d?.status)}`);
    await page.click("#cmp-refresh");
    for (const id of ids) await page.check(`#cmp-exp-list input[data-key="exp:${id}"]`);
    // The list shows the gains each ran with (from its resolved config).
    await page.waitForFunction((id) => /kp \[60, 60, 45\]/.test(document.querySelector(`[data-gains="${id}"]`)?.textContent ?? ""), ids[0], { timeout: 10000 });
    await page.click("#cmp-go");
    await page.waitForSelector("#cmp-result .cmp-table", { timeout: 10000 });
    const cells = await ui(() => window.auvtune.compare.view());
    const digits = { settling_2pct_s: 3, settling_5pct_s: 3, max_overshoot_pct: 1, geodesic_iae_deg_s: 2, control_energy_N2m2s: 1, peak_torque_Nm: 1, saturated_pct: 1 };
    let compared = 0;
    for (const c of cells) {
      const d = docs[ids.indexOf(c.key.slice(4))];
      const s = d.metrics.segments.find((x) => x.index === c.seg);
      const step = s.axes.roll.defined || s.axes.pitch.defined || s.axes.yaw.defined;
      const api = c.metric === "saturated_pct" ? 100 * s.saturated_share : s[c.metric];
      const stepOnly = ["settling_2pct_s", "settling_5pct_s", "max_overshoot_pct"].includes(c.metric);
      const want = stepOnly && !step ? "n/a" : api === null ? "not settled" : api.toFixed(digits[c.metric]);
      assert(c.text === want, `${c.key} segment ${c.seg} ${c.metric}: page ${c.text}, API ${api} (${want})`);
      if (typeof api === "number" && want !== "n/a") assert(Number(c.value) === api, `${c.metric}: page value ${c.value}, API ${api}`);
      compared++;
    }
    assert(compared === 2 * 10 * 7, `${compared} cells compared`);
    const dir = mkdtempSync(join(tmpdir(), "auvtune-cmp-"));
    try {
      execFileSync(serverBinary(), ["compare", "--scenario", "paper-table4", "--json", join(dir, "c.json")], { stdio: "ignore" });
      const cli = JSON.parse(readFileSync(join(dir, "c.json"), "utf8")).verdict;
      const shown = await page.textContent("#cmp-verdict strong");
      assert(shown === cli, `page verdict "${shown}", auvtune compare "${cli}"`);
      console.log(`    verdict: ${cli}`);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
    const stamps = await page.textContent("#cmp-stamps");
    assert(/pid, scenario paper-table4/.test(stamps) && /lambda \[25, 20, 20\]/.test(stamps), `stamps: ${stamps}`);
    await page.waitForSelector("#cmp-plot .uplot", { timeout: 10000 });
    await page.locator("#compare-panel").screenshot({ path: join(shots, "w01-compare.png") });
  });

  await check("Sweeps: a shipped spec started and cancelled from the page", async () => {
    await page.selectOption("#sweep-source", "shipped:pid-gain-grid.json");
    await page.click("#sweep-start");
    await page.waitForFunction(() => /running: [1-9]\d*\/880 runs · .* runs\/s · ETA/.test(document.getElementById("sweep-progress-text").textContent), null, { timeout: 15000 });
    const id = (await rest(base, "GET", "/api/sweeps")).json.sweeps.at(-1).id;
    await page.locator("#sweeps-panel").screenshot({ path: join(shots, "w02-sweep-running.png") });
    await page.click("#sweep-cancel");
    await page.waitForFunction(() => document.getElementById("sweep-progress-text").dataset.status === "cancelled", null, { timeout: 15000 });
    const s = (await rest(base, "GET", `/api/sweeps/${id}`)).json;
    assert(s.status === "cancelled" && s.progress.done < 880, `sweep ${id}: ${s.status}, ${s.progress.done} done`);
  });

  await check("Sweeps: a form sweep runs to the end; a best run's gains applied live reach /api/config, another runs as an experiment", async () => {
    await page.selectOption("#sweep-source", "form");
    const rows = page.locator("#sweep-form .sweep-f-count");
    await rows.nth(0).fill("3");
    await rows.nth(1).fill("2");
    const spec = JSON.parse(await page.inputValue("#sweep-spec"));
    assert(spec.parameters.length === 2 && spec.parameters[0].path === "controllers.pid.kp", `spec ${JSON.stringify(spec)}`);
    await page.click("#sweep-start");
    const id = await until(async () => (await rest(base, "GET", "/api/sweeps")).json.sweeps.find((x) => x.name === "page-sweep")?.id, 10000);
    await page.waitForSelector(`#sweep-best[data-sweep="${id}"] tbody tr`, { timeout: 30000 });
    const doc = (await rest(base, "GET", `/api/sweeps/${id}`)).json;
    assert(doc.status === "done" && doc.runs === 6, `sweep ${id}: ${doc.status}, ${doc.runs} runs`);
    // The best runs are on screen in their scrolling box, not hidden below a tall header row.
    const firstRowShown = await page.locator("#sweep-best").evaluate((t) => {
      const wrap = t.closest(".table-wrap").getBoundingClientRect();
      const row = t.querySelector("tbody tr").getBoundingClientRect();
      return row.height > 0 && row.bottom <= wrap.bottom + 1 && t.querySelector("thead").getBoundingClientRect().height < 0.5 * wrap.height;
    });
    assert(firstRowShown, "the first best run is hidden below the table's header in its scrolling box");
    const shownOrder = await page.locator("#sweep-best tbody tr").evaluateAll((trs) => trs.map((tr) => Number(tr.dataset.index)));
    assert(JSON.stringify(shownOrder) === JSON.stringify(doc.summary.best.map((b) => b.index)), `order ${shownOrder} vs ${doc.summary.best.map((b) => b.index)}`);
    assert((await page.getAttribute("#sweep-summary-csv", "href")) === `/api/sweeps/${id}/summary.csv`, "summary.csv link");
    await page.waitForFunction(() => /^6 of 6 runs/.test(document.getElementById("sweep-scatter-note").textContent), null, { timeout: 10000 });
    const best = doc.summary.best[0];
    await page.click(`#sweep-best tr[data-index="${best.index}"] .sweep-apply`);
    const kp = best.parameters["controllers.pid.kp"], kd = best.parameters["controllers.pid.kd"];
    const ok = await until(async () => {
      // A torque that would saturate at this moment asks first; this test says yes.
      if (await page.isVisible("#gains-confirm")) await page.click("#gains-confirm-ok");
      const g = (await config()).controllers.pid;
      return g.kp.every((x) => Math.abs(x - kp) < 1e-9) && g.kd.every((x) => Math.abs(x - kd) < 1e-9);
    }, 10000);
    assert(ok, `config pid ${JSON.stringify((await config()).controllers.pid)} vs kp ${kp}, kd ${kd}; the panel says: ${await page.textContent("#sweep-progress-text")} ${await page.textContent("#sweeps-panel .error-line")}`);
    const other = doc.summary.best[1];
    await page.click(`#sweep-best tr[data-index="${other.index}"] .sweep-exp`);
    await page.waitForSelector(`#sweep-best tr[data-index="${other.index}"] .sweep-exp[data-experiment]`, { timeout: 10000 });
    const eid = await page.getAttribute(`#sweep-best tr[data-index="${other.index}"] .sweep-exp`, "data-experiment");
    const req = (await rest(base, "GET", `/api/experiments/${eid}`)).json.request;
    const okp = other.parameters["controllers.pid.kp"];
    assert(JSON.stringify(req.overrides["controllers.pid.kp"]) === JSON.stringify([okp, okp, okp]), `overrides ${JSON.stringify(req.overrides)}`);
    await page.locator("#sweeps-panel").screenshot({ path: join(shots, "w03-sweep-done.png") });
  });

  await check("a 99999 gain asks for confirmation, and Cancel sends nothing", async () => {
    const before = JSON.stringify((await config()).controllers.pid);
    const events = await ui(() => window.auvtune.log().filter((l) => l.kind === "gains").length);
    await page.fill("#gain-pid-kp-0", "99999");
    await page.click("#apply-pid");
    await page.waitForSelector("#gains-confirm[open]", { timeout: 10000 });
    const why = await page.textContent("#gains-confirm-list");
    assert(/kp\[0\] = 99999 is 1.67e\+3x|kp\[0\] = 99999 is 1670x|kp\[0\] = 99999 is 1667x/.test(why) || /kp\[0\] = 99999/.test(why), `dialog says: ${why}`);
    await page.screenshot({ path: join(shots, "w04-confirm.png") });
    await page.click("#gains-confirm-cancel");
    await sleep(500);
    assert(JSON.stringify((await config()).controllers.pid) === before, `config changed: ${JSON.stringify((await config()).controllers.pid)}`);
    assert((await ui(() => window.auvtune.log().filter((l) => l.kind === "gains").length)) === events, "a gains event came");
    assert(/cancelled/.test(await page.textContent("#gains-status-pid")), `status ${await page.textContent("#gains-status-pid")}`);
    await page.click("#revert-pid");
  });

  await check("a preset saved, still there after a reload, applied; Undo puts back the gains before; the log shows old and new", async () => {
    const mine = { kp: [70, 70, 50], kd: [30, 30, 20], ki: [8, 8, 4] };
    assert((await rest(base, "PUT", "/api/gains/pid", { gains: mine })).status === 200, "PUT gains");
    await page.waitForFunction(() => window.auvtune.gains()?.pid.kp[0] === 70, null, { timeout: 10000 });
    await page.selectOption("#preset-controller", "pid");
    await page.fill("#preset-name", "e2e-soft");
    await page.click("#preset-save");
    await page.waitForSelector('#preset-list li[data-preset="e2e-soft"]', { timeout: 10000 });
    const stored = (await rest(base, "GET", "/api/presets/e2e-soft")).json;
    assert(JSON.stringify(stored.gains.kp) === "[70,70,50]", `stored ${JSON.stringify(stored)}`);
    // Something else runs meanwhile; the page reloads.
    const other = { kp: [90, 90, 60], kd: [35, 35, 25], ki: [10, 10, 5] };
    assert((await rest(base, "PUT", "/api/gains/pid", { gains: other })).status === 200, "PUT gains");
    await page.reload();
    await openPage(page);
    await page.waitForSelector('#preset-list li[data-preset="e2e-soft"]', { timeout: 10000 });
    await page.click('#preset-list .preset-apply[data-preset="e2e-soft"]');
    const applied = await until(async () => JSON.stringify((await config()).controllers.pid.kp) === "[70,70,50]", 10000);
    assert(applied, `kp ${JSON.stringify((await config()).controllers.pid.kp)}`);
    const line = await until(() => ui(() => window.auvtune.log().find((l) => l.kind === "gains" && /by you/.test(l.text))?.text), 10000);
    assert(/kp \[90, 90, 60\] → \[70, 70, 50\]/.test(line ?? ""), `log line: ${line}`);
    await page.click("#gains-undo");
    const undone = await until(async () => JSON.stringify((await config()).controllers.pid.kp) === "[90,90,60]", 10000);
    assert(undone, `after undo kp ${JSON.stringify((await config()).controllers.pid.kp)}; the panel says: ${await page.textContent("#preset-status")} ${await page.textContent("#presets-panel .error-line")}`);
    await page.click("#paper-defaults");
    const paper = await until(async () => {
      const g = (await config()).controllers.pid;
      return JSON.stringify([g.kp, g.kd, g.ki]) === "[[60,60,45],[35,35,25],[10,10,5]]" ? g : null;
    }, 10000);
    assert(paper, `paper defaults: ${JSON.stringify((await config()).controllers.pid)}`);
    await page.locator("#presets-panel").screenshot({ path: join(shots, "w05-presets.png") });
  });

  await check("end of schedule: hold stops the vehicle on paper-table4 with no wall contact", async () => {
    await page.selectOption("#end-choice", "hold");
    await page.click("#end-reset");
    await until(async () => (await config()).scenario.end === "hold", 10000);
    await page.waitForFunction(() => window.__contactEvents !== undefined);
    const contacts0 = await ui(() => window.__contactEvents);
    assert((await rest(base, "PUT", "/api/sim/speed", { speed: 10 })).status === 200, "speed 10");
    await page.waitForFunction(() => document.getElementById("end-status").classList.contains("ended"), null, { timeout: 40000 });
    const endText = await page.textContent("#end-status");
    assert(/ended at t = 50\.00 s: hold/.test(endText), `end: ${endText}`);
    // On: 25 s more of simulated time, held.
    await until(async () => (await rest(base, "GET", "/api/state")).json.sample.t > 75, 30000, 200);
    await rest(base, "PUT", "/api/sim/speed", { speed: 1 });
    const s = (await rest(base, "GET", "/api/state")).json.sample;
    const contacts = (await ui(() => window.__contactEvents)) - contacts0;
    assert(contacts === 0, `${contacts} contact events after the reset`);
    assert(Math.abs(s.u) < 0.02, `surge speed ${s.u} m/s at t = ${s.t}`);
    assert(/schedule ended at t = 50\.00 s: hold/.test((await ui(() => window.auvtune.log().map((l) => l.text).join("\n")))), "no end line in the log");
    console.log(`    at t = ${s.t.toFixed(1)} s: u = ${s.u.toExponential(2)} m/s, x = ${s.x.toFixed(2)} m`);
    await page.locator("#end-panel").screenshot({ path: join(shots, "w06-end.png") });
  });

  await check("kept runs outlive a reload, with their gains and metrics", async () => {
    // The hold check left the run at t > 75 s: all ten segments have closed.
    await page.click("#keep-run");
    const mine = await until(() => ui(() => window.auvtune.kept().at(-1)), 10000);
    assert(mine && mine.stamp.gains?.kp && mine.stamp.segments.length >= 1, `kept: ${JSON.stringify(mine)?.slice(0, 300)}`);
    const finishedBefore = await page.locator("#segments-table tbody tr").count();
    assert(finishedBefore >= 1, "finished segments listed before the reload");
    await page.reload();
    await openPage(page);
    // The finished segments come back too (hello's finished_segments).
    await page.waitForFunction((n) => document.querySelectorAll("#segments-table tbody tr").length >= n, finishedBefore, { timeout: 10000 });
    const back = await until(() => ui(() => (window.auvtune.kept().length ? window.auvtune.kept() : null)), 10000);
    const same = back?.find((k) => k.label === mine.label);
    assert(same && JSON.stringify(same.stamp) === JSON.stringify(mine.stamp), `after reload: ${JSON.stringify(back)?.slice(0, 300)}`);
    console.log(`    kept ${mine.label}: ${mine.stamp.segments.length} segments, kp ${JSON.stringify(mine.stamp.gains.kp)}`);
    await page.waitForFunction(() => document.querySelectorAll("#cmp-kept-list li[data-kept]").length >= 1, null, { timeout: 10000 });
  });

  await check("contact events merge into lines with a count and a duration", async () => {
    const c0 = await ui(() => window.__contactEvents);
    const lines0 = await ui(() => window.auvtune.log().filter((l) => l.contacts).length);
    assert((await rest(base, "POST", "/api/sim/reset", { scenario: "tank-bump" })).status === 200, "reset tank-bump");
    await rest(base, "PUT", "/api/sim/speed", { speed: "max" });
    await until(() => ui((c) => window.__contactEvents - c >= 4, c0), 20000, 100);
    // Paused, so that the events and the lines are read at one moment.
    await rest(base, "POST", "/api/sim/pause");
    await rest(base, "PUT", "/api/sim/speed", { speed: 1 });
    await sleep(500);
    const seen = await ui(() => ({ events: window.__contactEvents, groups: window.auvtune.log().filter((l) => l.contacts) }));
    const events = seen.events - c0;
    const groups = seen.groups.slice(lines0);
    const counted = groups.reduce((n, g) => n + g.contacts.begins + g.contacts.ends, 0);
    assert(events >= 4, `${events} contact events`);
    assert(counted === events, `${counted} events in the lines, ${events} received`);
    assert(groups.length < events, `${groups.length} lines for ${events} events`);
    const merged = groups.find((g) => g.contacts.begins + g.contacts.ends > 1);
    assert(merged && /^contact ×\d+ \(\d+ begin, \d+ end\) over \d+\.\d{3} s from t = /.test(merged.text), `lines: ${groups.map((g) => g.text).join(" | ")}`);
    console.log(`    ${events} contact events in ${groups.length} lines: ${merged.text}`);
    // The filter hides them.
    await page.uncheck("#log-show-contact");
    const visible = await page.locator('#event-log li[data-kind="contact"]:not(.hidden)').count();
    assert(visible === 0, `${visible} contact lines shown with the filter off`);
    await page.check("#log-show-contact");
    await page.locator("#events-panel").screenshot({ path: join(shots, "w07-events.png") });
    await rest(base, "POST", "/api/sim/reset", { scenario: "paper-table4" });
    await rest(base, "POST", "/api/sim/resume");
  });

  assert(pageErrors.length === 0, `page errors: ${pageErrors.join(" | ")}`);
} catch (e) {
  checks.failed++;
  console.log(`not ok - the test stopped: ${e.stack ?? e}`);
} finally {
  await browser.close();
  await server.stop();
}
console.log(`${checks.passed} passed, ${checks.failed} failed (${((Date.now() - started) / 1000).toFixed(1)} s)`);
if (pageErrors.length) console.log(`page errors: ${pageErrors.join(" | ")}`);
process.exit(checks.failed || pageErrors.length ? 1 : 0);
