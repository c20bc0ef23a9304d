// The dashboard: wires the connection, the telemetry, the plots, the 3D view and the panels,
// and draws at most once per animation frame, only when something changed.

import "./style.css";
import { AnalysisPanel } from "./analysis_panel";
import { api } from "./api";
import { Connection, type ConnState } from "./connection";
import { byId, h, setText } from "./dom";
import { GainsPanel } from "./gains_panel";
import { GainsTabs } from "./gains_tabs";
import { healthBadge, RealTimeFactor, RecentCounter, rtfText } from "./header";
import { SHORTCUTS, shortcutFor } from "./shortcuts";
import { nextPref, parsePref, resolveTheme, type ThemePref } from "./theme";
import { ExperimentsPanel, MetricsPanel, RunsPanel, SchedulePanel, SetpointPanel, SimPanel } from "./panels";
import { ComparePanel } from "./compare_panel";
import { EndPanel } from "./end_panel";
import { diffText, EventLog } from "./event_log";
import { KeptStore, stampOf } from "./kept_store";
import { GainsGuard, PresetsPanel } from "./presets_panel";
import { SweepsPanel } from "./sweeps_panel";
import { liveState } from "./gains_safety";
import { PlotBoard, PLOT_DEFS } from "./plots";
import { PlantPanel } from "./plant_panel";
import { disturbanceOn, type Plant } from "./plant";
import { SnapshotPanel } from "./snapshot_panel";
import { sweepFromEvent, SweepTracker } from "./sweeps";
import { tuneEnded, tuneFromEvent } from "./tune";
import { TunePanel } from "./tune_panel";
import { ringToCsv } from "./csv";
import { Telemetry } from "./telemetry";
import { View3D } from "./view3d";
import type { ColumnInfo, Config, EventMsg, Hello, LiveSchedule, Status } from "./protocol";
import type { ControllerName, Gains, ScheduleRow } from "./validate";

const tm = new Telemetry(1000);
let config: Config | null = null;
let gains: Record<string, Gains> | null = null;
let controller = "pid";
let liveSchedule: LiveSchedule | null = null;
let status: Status = { t: 0, running: true, speed: 1, fault: null };
let wantedRate = 0; // the stream rate chosen on the page (0: the server's full rate)
let serverRate = 1000; // the server's full stream rate (hello)
let streamRate = 1000; // what this connection receives now

// --- connection -------------------------------------------------------------------------
const conn = new Connection({
  hello: onHello,
  state: (b) => {
    tm.ingest(b);
    requestFrame();
  },
  event: onEvent,
  dropped: (n) => {
    tm.dropped = n;
  },
  status: onConnState,
});
const send = (type: string, body: Record<string, unknown> = {}) => conn.send(type, body);

// --- layout -----------------------------------------------------------------------------
// The Tune column (run controls, setpoint, gains) beside the plots; the 3D view and the live
// metrics in #side; everything else in #workflow's #bench below (index.html).
const tuneCol = byId("tune-col");
const side = byId("side");
const bench = byId("bench");
const view = new View3D(side);
const viewBar = h("div", { class: "toolbar view-bar" });
const follow = h("input", { type: "checkbox", id: "view-follow" });
follow.checked = true;
follow.addEventListener("change", () => {
  view.setFollow(follow.checked);
  requestFrame();
});
viewBar.append(
  h("label", { for: "view-follow" }, follow, " follow the vehicle"),
  h("span", { class: "dim" }, "solid: vehicle · wireframe: desired attitude · blue: trail · red: contact"),
  h("span", { class: "dim hidden", id: "view-thrust-legend" }, " · arrows: thrust per thruster (force on the vehicle; faint line: its range)"),
);
side.append(viewBar);
const simPanel = new SimPanel(send);
const setpoints = new SetpointPanel(send);
const metrics = new MetricsPanel();
const snapshot = new SnapshotPanel();
side.append(metrics.root, snapshot.root);
const sweeps = new SweepTracker();
const endPanel = new EndPanel();
side.append(endPanel.root);

// Every gain change from the page goes through the guard (confirmation, undo).
const sendGains = (c: ControllerName, g: Gains) => send("set_gains", { controller: c, gains: g });
const guard = new GainsGuard({ send: sendGains, liveGains: () => gains, state: () => liveState(tm), torqueLimit: () => config?.controllers.torque_limit ?? 50 });
guard.activeController = () => controller;
const guardHooks = { confirm: (c: ControllerName, g: Gains) => guard.confirm(c, g), applied: guard.applied.bind(guard), before: (c: ControllerName) => gains?.[c] };
const gainPanels = {
  pid: new GainsPanel("pid", (g) => sendGains("pid", g), () => conn.session, guardHooks),
  adaptive: new GainsPanel("adaptive", (g) => sendGains("adaptive", g), () => conn.session, guardHooks),
};
const gainTabs = new GainsTabs({ pid: gainPanels.pid.root, adaptive: gainPanels.adaptive.root });
tuneCol.append(simPanel.root, setpoints.root, gainTabs.root);
const presets = new PresetsPanel(guard, () => gains, () => controller);
const plantPanel = new PlantPanel((plant) => send("set_plant", { plant }), () => conn.session, () => (tm.ring.length ? tm.ring.lastT : status.t));
plantPanel.onPlant = (p) => applyPlant(p);
const schedule = new SchedulePanel();
const board = new PlotBoard(byId("plots"), tm, () => config);
const runs = new RunsPanel(tm, exportCsv);
runs.onOverlayChange = (r) => {
  board.setOverlays(r);
  requestFrame();
};
const experiments = new ExperimentsPanel(tm, () => gains, () => config?.plant ?? null);
const tunePanel = new TunePanel(send, () => controller, () => config?.scenario.schedule, guardHooks);
const analysisPanel = new AnalysisPanel();
const log = new EventLog();
const kept = new KeptStore(tm, (run) => stampOf(run, { scenario: config?.scenario.name ?? "?", gains, segments: tm.finishedSegments }));
const compare = new ComparePanel(kept);
const sweepsPanel = new SweepsPanel(guard, () => gains);
sweepsPanel.onExperiment = () => void compare.refresh();
bench.append(presets.root, analysisPanel.root, plantPanel.root, schedule.root, runs.root, experiments.root, compare.root,
  h("div", { class: "jobs-row", id: "jobs-row" }, sweepsPanel.root, tunePanel.root), log.root);

simPanel.onStreamRate = (hz) => {
  wantedRate = hz;
  void applyStreamRate();
};

/**
 * The rate to ask for: the chosen one, lowered when the simulation runs faster than real
 * time, so that the page receives at most the chosen number of samples per wall-clock second
 * (at 10x and 1 kHz it would otherwise parse 10,000 a second; at "max", far more).
 */
function targetRate(): number {
  const chosen = wantedRate || serverRate;
  const speed = status.speed === "max" ? 1000 : status.speed;
  return Math.max(1, Math.min(chosen, Math.round(chosen / Math.max(1, speed))));
}

async function applyStreamRate(): Promise<void> {
  const hz = targetRate();
  if (hz === streamRate || conn.state !== "open") return;
  try {
    const ack = await send("stream", { rate_hz: hz });
    streamRate = Number(ack.rate_hz ?? hz);
    tm.resize(streamRate);
  } catch (e) {
    simPanel.showError(`stream rate refused: ${(e as Error).message}`);
  }
}

// Plot toolbar: window, freeze, zoom out, CSV, which plots.
const toolbar = byId("plot-toolbar");
const windowSel = h("select", { id: "window", "aria-label": "time window" },
  ...[10, 30, 60, 120, 300].map((s) => h("option", { value: String(s) }, s < 60 ? `${s} s` : `${s / 60} min`)));
windowSel.value = "30";
windowSel.addEventListener("change", () => {
  board.setWindow(Number(windowSel.value));
  requestFrame();
});
const freezeBtn = h("button", { type: "button", id: "freeze", title: "stop the plots moving; the simulation runs on" }, "Freeze plots");
freezeBtn.addEventListener("click", () => {
  if (board.frozen) board.resume();
  else board.freeze();
  requestFrame();
});
board.onFreezeChange = (f) => {
  freezeBtn.textContent = f ? "Resume plots" : "Freeze plots";
  freezeBtn.classList.toggle("active", f);
  frozenNote.textContent = f ? "frozen: drag to zoom, double-click to zoom out" : "";
};
const frozenNote = h("span", { class: "dim", id: "frozen-note" });
const zoomOut = h("button", { type: "button", id: "zoom-out" }, "Zoom out");
zoomOut.addEventListener("click", () => {
  board.zoomOut();
  requestFrame();
});
const csvBtn = h("button", { type: "button", id: "toolbar-csv" }, "CSV");
csvBtn.addEventListener("click", exportCsv);
const plotToggles = h("span", { class: "plot-toggles" },
  ...PLOT_DEFS.map((d) => {
    const cb = h("input", { type: "checkbox", id: `show-${d.key}`, "data-plot": d.key });
    cb.checked = true;
    cb.addEventListener("change", () => {
      board.setVisible(d.key, cb.checked);
      requestFrame();
    });
    const names: Record<string, string> = { rates_ned: "rates NED", theta_hat: "Θ̂ Î", theta_hat_a: "Θ̂ â" };
    return h("label", { for: `show-${d.key}`, title: d.title }, cb, ` ${names[d.key] ?? d.key}`);
  }));
// A plot that means nothing with this plant (thrust with the torque box) is off, its toggle too.
board.onAvailability = () => {
  for (const p of board.plots) {
    const cb = document.getElementById(`show-${p.def.key}`) as HTMLInputElement | null;
    if (!cb) continue;
    cb.disabled = !p.available;
    cb.parentElement!.classList.toggle("unavailable", !p.available);
    cb.parentElement!.title = p.available ? p.def.title : `${p.def.title}: ${p.def.note ?? "not available"}`;
  }
};
board.onAvailability();
toolbar.append(h("label", { for: "window" }, "window "), windowSel, freezeBtn, zoomOut, csvBtn, frozenNote, plotToggles);

function exportCsv(): void {
  const { ring, i0, i1 } = board.visible();
  const blob = new Blob([ringToCsv(ring, i0, i1)], { type: "text/csv" });
  const a = h("a", { href: URL.createObjectURL(blob), download: `auvtune-${board.xMin.toFixed(2)}-${board.xMax.toFixed(2)}.csv` });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}

// --- server messages --------------------------------------------------------------------
function onConnState(s: ConnState, detail: string): void {
  const el = byId("conn");
  el.className = `conn ${s}`;
  el.textContent = s === "open" ? "connected" : detail;
  el.title = detail;
  if (s !== "open") log.add(`connection ${detail}`, "warn");
}

/** A new resolved plant (an ack here, a plant event from anyone): the plots and the 3D view follow. */
function applyPlant(p: Plant, columns?: ColumnInfo[]): void {
  if (config) config.plant = p;
  if (columns) tm.setServerColumns(columns.map((c) => c.name));
  if (config) view.setConfig(config);
  board.configChanged();
  byId("view-thrust-legend").classList.toggle("hidden", p.actuators.model !== "thrusters");
  requestFrame();
}

function onHello(m: Hello): void {
  config = m.config;
  if (m.config.plant) {
    plantPanel.weightN = (m.config.vehicle.mass ?? NaN) * 9.81;
    plantPanel.setServer(m.config.plant);
    byId("view-thrust-legend").classList.toggle("hidden", m.config.plant.actuators.model !== "thrusters");
  }
  controller = m.controller;
  gainTabs.setActive(controller as ControllerName);
  gains = { pid: m.gains.pid, adaptive: m.gains.adaptive };
  liveSchedule = m.schedule;
  serverRate = m.stream_rate_hz;
  streamRate = serverRate; // a new connection starts at the full rate
  tm.resize(targetRate());
  tm.connected(controller, m.state?.sample?.t ?? 0);
  tm.restoreFinished(m.finished_segments);
  tm.current.controller = controller;
  view.setConfig(m.config);
  // A resynchronisation: what the server holds replaces what the page showed, except in
  // fields the user is editing.
  gainPanels.pid.setServer(m.gains.pid);
  gainPanels.adaptive.setServer(m.gains.adaptive);
  simPanel.setController(controller);
  simPanel.setScenarios(m.scenarios ?? [], m.config.scenario.name);
  experiments.setScenarios(m.scenarios ?? [m.config.scenario.name]);
  tunePanel.setScenarios(m.scenarios ?? [m.config.scenario.name], m.config.scenario.name);
  schedule.setLive(m.schedule);
  endPanel.setConfig(m.config.scenario);
  sweepsPanel.setScenarios(m.scenarios ?? [m.config.scenario.name], m.config.scenario.name);
  void presets.refresh();
  void compare.refresh();
  simPanel.setStreamRate(wantedRate || serverRate);
  if (m.state?.metrics) tm.metrics = m.state.metrics;
  if (m.columns) {
    const unknown = tm.setServerColumns(m.columns.map((c) => c.name));
    // Said once per page, not at every reconnection.
    if (unknown.length && conn.connects <= 1) log.add(`the server also streams (not plotted here): ${unknown.join(", ")}`);
  }
  board.configChanged();
  log.add(`hello: session ${m.session}, ${m.controller}, stream ${m.stream_rate_hz} Hz${conn.connects > 1 ? " (reconnected, resynchronised)" : ""}`);
  if (conn.connects > 1) analysisPanel.changed("reconnected: the gains may have changed meanwhile");
  // The running/paused state and speed are not in hello; ask. So for sweeps' progress.
  void refreshStatus();
  void refreshSweeps();
  requestFrame();
}

async function refreshStatus(): Promise<void> {
  try {
    const s = await api<{ status: Status }>("GET", "/api/state");
    status = s.status;
    simPanel.setRunning(status.running);
    simPanel.setSpeed(status.speed);
    simPanel.setFault(status.fault);
    void applyStreamRate();
  } catch {
    /* the next hello tries again */
  }
}

async function refreshConfig(): Promise<void> {
  try {
    const c = await api<Config>("GET", "/api/config");
    config = c;
    view.setConfig(c);
    endPanel.setConfig(c.scenario);
    if (c.plant) {
      plantPanel.weightN = (c.vehicle.mass ?? NaN) * 9.81;
      plantPanel.setServer(c.plant);
      byId("view-thrust-legend").classList.toggle("hidden", c.plant.actuators.model !== "thrusters");
    }
    if (c.live) {
      liveSchedule = c.live;
      schedule.setLive(c.live);
    }
    board.configChanged();
  } catch {
    /* keep the old one */
  }
}

/** Sweeps that started or ended while this page was not connected (their events are not repeated). */
async function refreshSweeps(): Promise<void> {
  try {
    const s = await api<{ sweeps: { id: string; status: string; runs: number; done: number }[] }>("GET", "/api/sweeps");
    sweeps.sync(s.sweeps);
    setText(byId("sweep-info"), sweeps.text());
  } catch {
    /* the events fill it in */
  }
}

function who(m: EventMsg): string {
  return m.by === conn.session ? "you" : String(m.by ?? "?");
}

function onEvent(m: EventMsg): void {
  const t = typeof m.t === "number" ? m.t : undefined;
  const at = t !== undefined ? ` at t = ${t.toFixed(2)} s` : "";
  if (m.event === "setpoint" || m.event === "schedule" || m.event === "controller") board.hurry();
  switch (m.event) {
    case "gains": {
      const c = m.controller as "pid" | "adaptive";
      const before = gains?.[c];
      if (gains) gains[c] = m.gains as Gains;
      gainPanels[c]?.setServer(m.gains as Gains);
      gainPanels[c]?.changedBy(String(m.by), t);
      log.add(`${c} gains set by ${who(m)}${at}: ${diffText(before, m.gains as Gains)}`, "", "gains");
      analysisPanel.changed(`${c} gains set by ${who(m)}`);
      break;
    }
    case "controller":
      controller = String(m.controller);
      simPanel.setController(controller);
      gainTabs.setActive(controller as ControllerName);
      tm.boundary("controller", t ?? tm.ring.lastT, controller);
      log.add(`controller ${controller} by ${who(m)}${at}`, "", "run");
      analysisPanel.changed(`controller ${controller} by ${who(m)}`);
      break;
    case "setpoint": {
      const row = m.setpoint as ScheduleRow;
      const old = currentRow();
      if (m.by !== "schedule") endPanel.replaced();
      liveSchedule = { schedule_start_s: t ?? 0, schedule: [row], smoothing: liveSchedule?.smoothing ?? { enabled: false, duration: 1 } };
      schedule.setLive(liveSchedule);
      setpoints.setRow(row);
      tm.boundary("setpoint", t ?? tm.ring.lastT, controller);
      const show = (r: ScheduleRow) => `(${r.phi_deg}, ${r.theta_deg}, ${r.psi_deg})°, u ${r.u} m/s`;
      log.add(`setpoint ${old ? `${show(old)} → ` : ""}${show(row)} by ${who(m)}${at}`, "", "setpoint");
      break;
    }
    case "schedule": {
      const start = Number(m.start_s ?? t ?? 0);
      liveSchedule = { schedule_start_s: start, schedule: m.schedule as ScheduleRow[], smoothing: liveSchedule?.smoothing ?? { enabled: false, duration: 1 } };
      schedule.setLive(liveSchedule);
      tm.boundary("schedule", start, controller);
      void refreshConfig(); // the smoothing is not in the event
      endPanel.replaced();
      log.add(`schedule of ${(m.schedule as unknown[]).length} rows by ${who(m)}${at}`, "", "setpoint");
      break;
    }
    case "reset":
      tm.boundary("reset", 0, controller);
      simPanel.setFault(null);
      void refreshConfig();
      log.add(`reset (${m.scenario}) by ${who(m)}`, "", "run");
      analysisPanel.changed(`reset by ${who(m)}`);
      break;
    case "plant": {
      const p = m.plant as Plant;
      plantPanel.setServer(p);
      plantPanel.changedBy(String(m.by), t);
      applyPlant(p, m.columns as ColumnInfo[] | undefined);
      const on = [p.hydrostatics.enabled && "hydrostatics", p.added_mass.enabled && "added mass", p.current.enabled && "current",
        disturbanceOn(p.disturbance) && "disturbance", p.sensors.enabled && "sensors", p.actuators.model === "thrusters" && "thrusters"].filter(Boolean);
      log.add(`plant set by ${who(m)}${at}: ${on.length ? on.join(", ") : "the paper's"}${on.length ? " on" : ""}`, "", "run");
      analysisPanel.changed(`plant set by ${who(m)}`);
      break;
    }
    case "paused":
    case "resumed":
      status.running = m.event === "resumed";
      simPanel.setRunning(status.running);
      log.add(`${m.event} by ${who(m)}${at}`, "", "run");
      break;
    case "speed":
      status.speed = m.speed as number | "max";
      simPanel.setSpeed(status.speed);
      void applyStreamRate();
      log.add(`speed ${m.speed} by ${who(m)}`, "", "run");
      break;
    case "fault":
      status.fault = String(m.fault);
      simPanel.setFault(status.fault);
      log.add(`fault: ${m.fault}${at}`, "bad");
      break;
    case "contact_begin":
    case "contact_end":
      log.contact(m.event === "contact_begin", t ?? tm.ring.lastT);
      break;
    case "segment":
      log.add(`segment ${m.segment}${at}`, "", "setpoint");
      break;
    case "end":
      log.add(`schedule ${endPanel.onEnd(m)}`, "", "setpoint");
      break;
    case "preset":
      void presets.refresh();
      log.add(`preset ${m.name} ${m.action} by ${who(m)}`, "", "gains");
      break;
    case "sweep": {
      const p = sweepFromEvent(m);
      if (!p) break;
      sweepsPanel.onEvent(p);
      if (sweeps.apply(p)) log.add(`sweep ${p.id} ${p.status} (${p.done}/${p.total} runs)`, p.status === "failed" ? "bad" : "", "jobs");
      setText(byId("sweep-info"), sweeps.text());
      break;
    }
    case "tune": {
      const p = tuneFromEvent(m);
      if (!p) break;
      tunePanel.onEvent(p);
      // One line per status, not per progress event (two a second).
      if (p.status !== "running" || p.done === 0) log.add(`tune ${p.id} ${p.status} (${p.done}/${p.total} evaluations)`, p.status === "failed" ? "bad" : "", "jobs");
      if (tuneEnded(p.status) && p.best !== null) log.add(`tune ${p.id}: best objective ${p.best.toPrecision(4)}`, "", "jobs");
      break;
    }
    case "experiment":
      experiments.onEvent(String(m.id), String(m.status));
      void compare.refresh();
      log.add(`experiment ${m.id} ${m.status}`, "", "jobs");
      break;
    default:
      log.add(`${m.event}${at}`);
  }
  requestFrame();
}

// --- drawing ----------------------------------------------------------------------------
let frameRequested = false;
let lastPanels = 0;
let fpsWindowStart = performance.now();
let lastView = 0;
const VIEW_PERIOD_MS = 1000 / 30 - 2;

function requestFrame(): void {
  if (frameRequested) return;
  frameRequested = true;
  requestAnimationFrame(frame);
}

function currentRow(): ScheduleRow | null {
  const s = liveSchedule?.schedule;
  if (!s?.length) return null;
  return s[Math.max(0, Math.min(s.length - 1, tm.segment))];
}

let frameMs = 0;
let renders0 = 0;
let drawsPerS = 0;

function frame(now: number): void {
  frameRequested = false;
  const t0 = performance.now();
  board.render();
  // The 3D view at most 30 times a second: the vehicle moves slowly, and without a GPU
  // (software WebGL) each of its frames costs more than all the plots together.
  if (tm.pose && tm.pose.t !== lastPoseT && now - lastView >= VIEW_PERIOD_MS) {
    lastView = now;
    lastPoseT = tm.pose.t;
    const r = tm.ring;
    const i = r.length - 1;
    const sp: [number, number, number] | null = i >= 0 ? [r.valueAt(tm.col("phi_d"), i), r.valueAt(tm.col("theta_d"), i), r.valueAt(tm.col("psi_d"), i)] : null;
    view.update(tm.pose, sp, tm.trail);
  }
  view.render();
  // uPlot draws in a microtask after setData; this one runs after those.
  queueMicrotask(() => (frameMs = 0.9 * frameMs + 0.1 * (performance.now() - t0)));
  if (now - fpsWindowStart >= 1000) {
    drawsPerS = ((board.renders - renders0) * 1000) / (now - fpsWindowStart);
    renders0 = board.renders;
    fpsWindowStart = now;
  }
  if (now - lastPanels > 200) {
    lastPanels = now;
    updatePanels();
  }
  for (const cb of frameListeners) cb(now);
}
let lastPoseT = NaN;

function updatePanels(): void {
  metrics.update(tm.metrics, tm.finishedSegments);
  runs.update();
  const row = currentRow();
  if (row) setpoints.setRow(row);
  const t = tm.ring.length ? tm.ring.lastT : status.t;
  setText(byId("sim-t"), `t ${t.toFixed(2)} s`);
  setText(byId("sim-ctrl"), controller === "pid" ? "intrinsic PID" : "adaptive");
  const run = byId("sim-run");
  setText(run, status.fault ? "FAULT" : status.running ? "running" : "paused");
  run.classList.toggle("paused", !status.running);
  run.classList.toggle("bad", !!status.fault);
  setText(byId("sim-speed"), `requested speed ${status.speed === "max" ? "max" : `${status.speed}×`}`);
  setText(byId("sim-rtf"), rtfText(rtf.value(), status.running && !status.fault));
  setText(byId("stream-info"), `${tm.batches} batches · ${tm.samples} samples · ${streamRate} Hz` + (tm.dropped || tm.gaps ? ` · dropped ${Math.max(tm.dropped, tm.gaps)}` : ""));
  setText(byId("perf-info"), `${frameMs.toFixed(1)} ms/frame · ${drawsPerS.toFixed(0)} plot draws/s`);
  showHealth();
}

// --- header: real-time factor and health -------------------------------------------------
const rtf = new RealTimeFactor(6000); // three polls of /api/health
const HEALTH_RECENT_S = 30;
const missedRecent = new RecentCounter(HEALTH_RECENT_S * 1000);
const droppedRecent = new RecentCounter(HEALTH_RECENT_S * 1000);
let serverHealth = { missed: 0, recent: 0, maxLagS: 0, steps: 0 };

/** The server's deadline count is in GET /api/health (PROTOCOL.md, REST reads); asked every 2 s. */
async function pollHealth(): Promise<void> {
  try {
    const j = await api<{ uptime_s: number; sim: { t: number; missed_deadlines: number; max_lag_s: number; steps: number } }>("GET", "/api/health");
    rtf.add(1000 * Number(j.uptime_s), Number(j.sim.t));
    const missed = Number(j.sim.missed_deadlines) || 0;
    serverHealth = { missed, recent: missedRecent.add(performance.now(), missed), maxLagS: Number(j.sim.max_lag_s) || 0, steps: Number(j.sim.steps) || 0 };
    setText(byId("lag-info"), `server: ${serverHealth.steps} steps · worst lateness ${(serverHealth.maxLagS * 1000).toFixed(0)} ms`);
    showHealth();
  } catch {
    /* the connection badge says why */
  }
}
setInterval(() => void pollHealth(), 2000);

let droppedRecentN = 0;
let lastDroppedTotal = -1;
function showHealth(): void {
  const dropped = Math.max(tm.dropped, tm.gaps);
  if (dropped !== lastDroppedTotal) {
    lastDroppedTotal = dropped;
    droppedRecentN = droppedRecent.add(performance.now(), dropped);
  }
  const b = healthBadge({
    missedDeadlines: serverHealth.missed, missedRecent: serverHealth.recent, maxLagS: serverHealth.maxLagS,
    dropped, droppedRecent: droppedRecentN, fault: status.fault, recentS: HEALTH_RECENT_S,
  });
  const el = byId("health");
  el.className = `health ${b.level}`;
  setText(el, b.text);
  el.title = b.title;
}

// --- theme ------------------------------------------------------------------------------
const systemDark = matchMedia("(prefers-color-scheme: dark)");
let themePref: ThemePref = parsePref(localStorage.getItem("auvtune.theme"));
function applyTheme(): void {
  const theme = resolveTheme(themePref, systemDark.matches);
  if (document.documentElement.dataset.theme === theme) return;
  document.documentElement.dataset.theme = theme;
  byId("theme-toggle").textContent = theme === "dark" ? "☀ light" : "☾ dark";
  board.rebuild(); // uPlot's axis and grid colours are set when a plot is built
  requestFrame();
}
byId("theme-toggle").addEventListener("click", () => {
  themePref = nextPref(themePref, systemDark.matches);
  if (themePref === "system") localStorage.removeItem("auvtune.theme");
  else localStorage.setItem("auvtune.theme", themePref);
  applyTheme();
});
systemDark.addEventListener("change", applyTheme);

// The Tune column sticks under the header, whose height depends on how it wraps.
new ResizeObserver(() => document.documentElement.style.setProperty("--hdr-h", `${byId("top").offsetHeight}px`)).observe(byId("top"));

// --- keyboard shortcuts -----------------------------------------------------------------
const help = byId("help");
help.append(
  h("h2", { id: "help-title" }, "Keyboard shortcuts"),
  h("table", {}, h("tbody", {}, ...SHORTCUTS.map((k) => h("tr", {}, h("td", {}, h("kbd", {}, k.key)), h("td", {}, k.what))))),
  h("p", { class: "hint" }, "Not while typing in a field: there the keys are the field's."),
);
const toggleHelp = (show = help.classList.contains("hidden")) => help.classList.toggle("hidden", !show);
byId("help-toggle").addEventListener("click", () => toggleHelp());
document.addEventListener("keydown", (ev) => {
  const action = shortcutFor(ev, ev.target as HTMLElement | null);
  if (!action) return;
  if (action === "close") {
    if (help.classList.contains("hidden")) return;
    toggleHelp(false);
    ev.preventDefault();
    return;
  }
  ev.preventDefault(); // space would scroll the page
  switch (action) {
    case "pause":
      byId("pause").click();
      break;
    case "step":
      byId<HTMLButtonElement>("step").click();
      break;
    case "reset":
      byId("reset").click();
      break;
    case "freeze":
      freezeBtn.click();
      break;
    case "help":
      toggleHelp();
      break;
  }
});

// The panels refresh a few times a second even when no data comes (paused, disconnected).
setInterval(requestFrame, 250);

// For the end-to-end and performance tests: read-only views of what the page holds.
const frameListeners = new Set<(now: number) => void>();
declare global {
  interface Window {
    auvtune: unknown;
  }
}
window.auvtune = {
  tm,
  board,
  conn,
  view,
  plots: () =>
    board.plots.map((p) => {
      const x = (p.u?.data[0] ?? []) as number[];
      return {
        key: p.def.key, points: x.length, xMin: x[0] ?? null, xMax: x[x.length - 1] ?? null, series: p.u?.series.length ?? 0,
        labels: p.series.map((s) => s.label), shown: p.visible && p.available,
        guides: (p.def.guides?.(config) ?? []).map((g) => ({ y: g.y, label: g.label ?? "" })),
      };
    }),
  plant: () => config?.plant ?? null,
  plantPanel,
  seriesLast: (plot: string, label: string) => {
    const p = board.plots.find((q) => q.def.key === plot);
    const i = p?.u?.series.findIndex((s) => s.label === label) ?? -1;
    if (!p?.u || i < 0) return null;
    const y = p.u.data[i] as (number | null)[] | undefined; // undefined until a rebuilt plot is drawn
    return y?.length ? y[y.length - 1] : null;
  },
  onFrame: (cb: (now: number) => void) => frameListeners.add(cb),
  offFrame: (cb: (now: number) => void) => frameListeners.delete(cb),
  controller: () => controller,
  tune: () => tunePanel.view(),
  analysis: () => analysisPanel.view(),
  axes: () => board.plots.map((p) => ({ key: p.def.key, unit: p.def.unit, x: String(p.u?.axes[0].label ?? ""), shown: p.visible && p.available })),
  readout: (plot: string) => board.plots.find((q) => q.def.key === plot)?.readout.textContent ?? null,
  compare,
  log: () => log.model.lines.map((l) => ({ kind: l.kind, text: l.text, contacts: l.contacts ?? null })),
  kept: () => kept.list().map((k) => ({ id: k.run.id, label: k.run.label, stamp: k.stamp })),
  gains: () => gains,
};

applyTheme();
conn.start();
void pollHealth();
requestFrame();
