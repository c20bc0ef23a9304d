// The side and bench panels: simulation controls, setpoints, the schedule editor, live
// metrics, kept runs, experiments and the event log. Each owns its DOM and talks to the
// server only through the functions it is given.

import { api, ApiError, apiText } from "./api";
import { CommandError } from "./connection";
import { ErrorLine, fmt, h, setText } from "./dom";
import { AXIS_COLUMNS, fmtMetric, hasStep, SEGMENT_COLUMNS, segmentRow, settleText } from "./format";
import { NumField } from "./fields";
import { parseCsv } from "./csv";
import { reportPath } from "./pictures";
import { gainsText, STAMP_KEYS } from "./compare";
import type { Ack, LiveSchedule, SegmentMetrics } from "./protocol";
import { livePlantOverrides, type Plant } from "./plant";
import type { Column, KeptRun, Telemetry } from "./telemetry";
import {
  fmtNum, parseNumber, ROW_KEYS, SETPOINT_SPECS, TABLE4, validateSchedule, validateSetpoint,
  type Gains, type ScheduleRow, type SetpointKey,
} from "./validate";

export type Send = (type: string, body?: Record<string, unknown>) => Promise<Ack>;

function errorText(e: unknown): string {
  if (e instanceof CommandError || e instanceof ApiError) return e.message;
  return String(e);
}

// ---------------------------------------------------------------------------------------
/** Controller switch, pause/resume, step, reset, speed, stream rate. */
export class SimPanel {
  readonly root: HTMLElement;
  private readonly ctrl: HTMLInputElement[];
  private readonly pauseBtn: HTMLButtonElement;
  private readonly stepBtn: HTMLButtonElement;
  private readonly stepN: HTMLInputElement;
  private readonly resetBtn: HTMLButtonElement;
  private readonly scenario: HTMLSelectElement;
  private readonly speed: HTMLSelectElement;
  private readonly rate: HTMLSelectElement;
  private readonly errors = new ErrorLine();
  private readonly fault: HTMLElement;
  running = true;
  onStreamRate: (hz: number) => void = () => {};

  constructor(private readonly send: Send) {
    this.ctrl = ["pid", "adaptive"].map((c) => h("input", { type: "radio", name: "controller", value: c, id: `ctrl-${c}` }));
    const ctrlBox = h(
      "div", { class: "radio-group", role: "radiogroup", "aria-label": "controller" },
      h("label", { for: "ctrl-pid" }, this.ctrl[0], " intrinsic PID"),
      h("label", { for: "ctrl-adaptive" }, this.ctrl[1], " adaptive"),
    );
    for (const r of this.ctrl) r.addEventListener("change", () => void this.run("set_controller", { controller: r.value }));
    this.pauseBtn = h("button", { type: "button", id: "pause" }, "Pause");
    this.pauseBtn.addEventListener("click", () => void this.run(this.running ? "pause" : "resume"));
    this.stepN = h("input", { type: "text", inputmode: "numeric", id: "step-n", class: "num short", value: "10", "aria-label": "control periods per step" });
    this.stepBtn = h("button", { type: "button", id: "step", title: "advance by this many control periods (paused only)" }, "Step");
    this.stepBtn.addEventListener("click", () => {
      const n = parseNumber(this.stepN.value);
      if (!Number.isInteger(n) || n < 1 || n > 100000) return this.errors.show(`steps = ${this.stepN.value} is out of range; valid: whole number in [1, 100000]`);
      void this.run("step", { steps: n });
    });
    this.scenario = h("select", { id: "scenario", "aria-label": "scenario" });
    this.scenario.addEventListener("change", () => (this.scenario.title = this.scenario.value));
    this.resetBtn = h("button", { type: "button", id: "reset", title: "start the scenario again (live gains kept)" }, "Reset");
    this.resetBtn.addEventListener("click", () => void this.run("reset", this.scenario.value ? { scenario: this.scenario.value } : {}));
    this.speed = h("select", { id: "speed", "aria-label": "speed" },
      ...["0.1", "0.25", "0.5", "1", "2", "5", "10", "max"].map((s) => h("option", { value: s }, s === "max" ? "max" : `${s}×`)));
    this.speed.value = "1";
    this.speed.addEventListener("change", () => void this.run("set_speed", { speed: this.speed.value === "max" ? "max" : Number(this.speed.value) }));
    this.rate = h("select", { id: "stream-rate", "aria-label": "stream rate", title: "samples per second this page receives" },
      ...[50, 100, 250, 500, 1000].map((r) => h("option", { value: String(r) }, `${r} Hz`)));
    this.rate.value = "1000";
    this.rate.addEventListener("change", () => this.onStreamRate(Number(this.rate.value)));
    this.fault = h("div", { class: "fault", role: "alert" });
    this.root = h(
      "section", { class: "panel sim", id: "sim-panel" },
      h("h2", {}, "Simulation"),
      h("div", { class: "row" }, h("span", { class: "lbl" }, "controller"), ctrlBox),
      h("div", { class: "row" }, this.pauseBtn, this.stepN, this.stepBtn, h("span", { class: "sep" }), this.scenario, this.resetBtn),
      h("div", { class: "row" }, h("label", { for: "speed", class: "lbl" }, "speed"), this.speed, h("label", { for: "stream-rate", class: "lbl" }, "stream"), this.rate),
      this.fault,
      this.errors.el,
    );
  }

  private async run(type: string, body: Record<string, unknown> = {}): Promise<void> {
    this.errors.clear();
    try {
      await this.send(type, body);
    } catch (e) {
      this.errors.show(`${type} refused: ${errorText(e)}`);
    }
  }

  setScenarios(names: string[], current: string): void {
    this.scenario.replaceChildren(...names.map((n) => h("option", { value: n }, n)));
    if (names.includes(current)) this.scenario.value = current;
    this.scenario.title = this.scenario.value; // the Tune column's select is narrower than long names
  }

  setController(c: string): void {
    for (const r of this.ctrl) r.checked = r.value === c;
  }

  setRunning(running: boolean): void {
    this.running = running;
    this.pauseBtn.textContent = running ? "Pause" : "Resume";
    this.pauseBtn.classList.toggle("paused", !running);
    this.stepBtn.disabled = running;
  }

  setSpeed(s: number | "max"): void {
    this.speed.value = s === "max" ? "max" : String(s);
  }

  setStreamRate(hz: number): void {
    this.rate.value = String(hz);
  }

  setFault(f: string | null): void {
    this.fault.textContent = f ? `fault: ${f} (Reset clears it)` : "";
    this.fault.classList.toggle("shown", !!f);
  }

  showError(msg: string): void {
    this.errors.show(msg);
  }
}

// ---------------------------------------------------------------------------------------
/** φ, θ, ψ and surge speed: each applied on slider release or Enter. */
export class SetpointPanel {
  readonly root: HTMLElement;
  readonly fields = new Map<SetpointKey, NumField>();
  private readonly errors = new ErrorLine();
  private readonly status: HTMLElement;

  constructor(private readonly send: Send) {
    const rows: HTMLElement[] = [];
    for (const [key, spec] of Object.entries(SETPOINT_SPECS) as [SetpointKey, (typeof SETPOINT_SPECS)[SetpointKey]][]) {
      const f = new NumField({
        id: `sp-${key}`, label: `${spec.label} [${spec.unit}]`, spec,
        onCommit: (v, field) => void this.commit(key, v, field),
      });
      this.fields.set(key, f);
      rows.push(f.root);
    }
    this.status = h("div", { class: "status", id: "setpoint-status" });
    this.root = h(
      "section", { class: "panel setpoints", id: "setpoint-panel" },
      h("h2", {}, "Setpoint"),
      h("p", { class: "hint" }, "Applied on slider release or Enter; Esc reverts. A setpoint replaces the running schedule."),
      ...rows, this.status, this.errors.el,
    );
  }

  private async commit(key: SetpointKey, v: number, field: NumField): Promise<void> {
    const errs = validateSetpoint({ [key]: v });
    if (errs.length) {
      field.setError(Number.isNaN(v) ? errs[0].message.replace("= NaN", `= "${field.input.value}"`) : errs[0].message);
      this.status.textContent = `${key} not sent`;
      return;
    }
    field.setError(null);
    this.errors.clear();
    const sent = performance.now();
    this.status.textContent = `sending ${key} = ${fmtNum(v)}…`;
    try {
      const ack = await this.send("set_setpoint", { [key]: v });
      field.markDirty(false);
      const row = ack.setpoint as ScheduleRow | undefined;
      if (row) this.setRow(row, true);
      this.status.textContent = `${key} = ${fmtNum(v)} applied at t = ${(ack.t ?? 0).toFixed(2)} s (${(performance.now() - sent).toFixed(0)} ms)`;
    } catch (e) {
      const err = e as CommandError;
      const target = (err.field && this.fields.get(err.field as SetpointKey)) || field;
      target.setError(`refused: ${errorText(e)}`);
      this.status.textContent = "refused by the server; nothing changed";
    }
  }

  /** The target now (row of the live schedule); edited fields keep what the user typed. */
  setRow(row: ScheduleRow, force = false): void {
    for (const [key, f] of this.fields) f.setServer(row[key], force && !f.editing ? true : false);
  }
}

// ---------------------------------------------------------------------------------------
/** The schedule table: Table 4 preset, rows added and removed, validated, then PUT /api/schedule. */
export class SchedulePanel {
  readonly root: HTMLElement;
  private readonly body: HTMLTableSectionElement;
  private readonly smoothOn: HTMLInputElement;
  private readonly smoothDur: HTMLInputElement;
  private readonly errors = new ErrorLine();
  private readonly status: HTMLElement;
  private readonly live: HTMLElement;
  private liveSchedule: LiveSchedule | null = null;
  /** The table holds the user's rows (typed in, a preset, rows added or removed), not the live ones. */
  private edited = false;

  constructor() {
    this.body = h("tbody");
    this.body.addEventListener("input", () => (this.edited = true));
    const head = h("thead", {}, h("tr", {}, ...["t [s]", "u [m/s]", "φ [deg]", "θ [deg]", "ψ [deg]", ""].map((x) => h("th", {}, x))));
    this.smoothOn = h("input", { type: "checkbox", id: "smooth-on" });
    this.smoothDur = h("input", { type: "text", inputmode: "decimal", id: "smooth-dur", class: "num short", value: "1" });
    const preset = h("button", { type: "button", id: "preset-table4" }, "Table 4 preset");
    preset.addEventListener("click", () => {
      this.setRows(TABLE4);
      this.edited = true;
    });
    const fromLive = h("button", { type: "button", id: "schedule-from-live" }, "Load live");
    fromLive.addEventListener("click", () => this.showLive());
    const add = h("button", { type: "button", id: "row-add" }, "Add row");
    add.addEventListener("click", () => {
      this.addRow();
      this.edited = true;
    });
    const apply = h("button", { type: "button", class: "primary", id: "schedule-apply" }, "Apply schedule");
    apply.addEventListener("click", () => void this.apply());
    this.status = h("span", { class: "status", id: "schedule-status" });
    this.live = h("p", { class: "hint", id: "schedule-live" });
    this.root = h(
      "section", { class: "panel schedule", id: "schedule-panel" },
      h("h2", {}, "Schedule"),
      this.live,
      h("div", { class: "table-wrap" }, h("table", { class: "grid", id: "schedule-table" }, head, this.body)),
      h("div", { class: "row" }, h("label", { for: "smooth-on" }, this.smoothOn, " minimum-jerk smoothing over"), this.smoothDur, h("span", {}, "s")),
      h("div", { class: "actions" }, preset, fromLive, add, apply, this.status),
      this.errors.el,
    );
    this.setRows(TABLE4);
  }

  /** The schedule running now. The table follows it (a setpoint is a one-row schedule) unless the user is editing rows. */
  setLive(s: LiveSchedule): void {
    this.liveSchedule = s;
    if (!this.edited) this.showLive();
    this.live.textContent = `Running: ${s.schedule.length} row${s.schedule.length === 1 ? "" : "s"} from t = ${s.schedule_start_s.toFixed(2)} s` +
      (s.smoothing?.enabled ? `, smoothing ${s.smoothing.duration} s` : "") + ". Times count from when a schedule is applied.";
  }

  private showLive(): void {
    if (!this.liveSchedule) return;
    this.setRows(this.liveSchedule.schedule, this.liveSchedule.smoothing);
    this.edited = false;
    // The server's schedule event may come after PUT's answer: the table this page applied
    // keeps its "applied at" line; another schedule clears it.
    if (JSON.stringify(this.liveSchedule.schedule) !== this.appliedJson) this.status.textContent = "";
  }

  private appliedJson = "";

  setRows(rows: readonly ScheduleRow[], smoothing?: { enabled: boolean; duration: number }): void {
    this.body.replaceChildren();
    for (const r of rows) this.addRow(r);
    if (smoothing) {
      this.smoothOn.checked = smoothing.enabled;
      this.smoothDur.value = fmtNum(smoothing.duration);
    }
    this.errors.clear();
  }

  private addRow(r?: ScheduleRow): void {
    const last = this.read().rows.at(-1);
    const row = r ?? { t: last ? last.t + 5 : 0, u: last?.u ?? 0.4, phi_deg: 0, theta_deg: 0, psi_deg: 0 };
    const tr = h("tr");
    for (const k of ROW_KEYS) {
      const input = h("input", { type: "text", inputmode: "decimal", class: "num cell", "data-key": k, value: fmtNum(row[k]), "aria-label": k });
      tr.append(h("td", {}, input));
    }
    const del = h("button", { type: "button", class: "icon", title: "remove this row", "aria-label": "remove row" }, "×");
    del.addEventListener("click", () => {
      tr.remove();
      this.edited = true;
    });
    tr.append(h("td", {}, del));
    this.body.append(tr);
  }

  private read(): { rows: ScheduleRow[]; cells: HTMLInputElement[][]; shown: Map<string, string> } {
    const rows: ScheduleRow[] = [];
    const cells: HTMLInputElement[][] = [];
    const shown = new Map<string, string>(); // "schedule[2].t" -> what is typed there
    for (const tr of Array.from(this.body.rows)) {
      const inputs = Array.from(tr.querySelectorAll<HTMLInputElement>("input.cell"));
      const r = {} as ScheduleRow;
      inputs.forEach((inp) => {
        r[inp.dataset.key as keyof ScheduleRow] = parseNumber(inp.value);
        shown.set(`schedule[${rows.length}].${inp.dataset.key}`, inp.value);
      });
      rows.push(r);
      cells.push(inputs);
    }
    return { rows, cells, shown };
  }

  private mark(cells: HTMLInputElement[][], fields: { field: string; message: string }[]): void {
    for (const row of cells) for (const c of row) c.classList.remove("invalid");
    this.smoothDur.classList.remove("invalid");
    for (const f of fields) {
      const m = /^schedule\[(\d+)\]\.(\w+)/.exec(f.field);
      if (m) cells[Number(m[1])]?.find((c) => c.dataset.key === m[2])?.classList.add("invalid");
      if (f.field.startsWith("smoothing")) this.smoothDur.classList.add("invalid");
    }
    if (fields.length) this.errors.show(fields.map((f) => f.message).join("\n"));
    else this.errors.clear();
  }

  async apply(): Promise<void> {
    const { rows, cells, shown } = this.read();
    shown.set("smoothing.duration", this.smoothDur.value);
    const smoothing = { enabled: this.smoothOn.checked, duration: parseNumber(this.smoothDur.value) };
    const errs = validateSchedule(rows, smoothing, shown);
    if (errs.length) {
      this.mark(cells, errs);
      this.status.textContent = "not sent: fix the marked cells";
      return;
    }
    this.mark(cells, []);
    this.status.textContent = "sending…";
    try {
      const body: Record<string, unknown> = { schedule: rows };
      if (smoothing.enabled || this.liveSchedule?.smoothing?.enabled) body.smoothing = smoothing.enabled ? smoothing : { enabled: false, duration: this.liveSchedule?.smoothing?.duration ?? 1 };
      const res = await api<{ t: number }>("PUT", "/api/schedule", body);
      this.edited = false; // the table is what runs now
      this.appliedJson = JSON.stringify(rows);
      this.status.textContent = `applied at t = ${res.t.toFixed(2)} s`;
    } catch (e) {
      const err = e as ApiError;
      this.mark(cells, [{ field: err.field ?? "", message: `refused: ${err.message}` }]);
      this.status.textContent = "refused by the server; nothing changed";
    }
  }
}

// ---------------------------------------------------------------------------------------
// ---------------------------------------------------------------------------------------
/** Step-response metrics of the running segment, and the final ones of the last segments. */
export class MetricsPanel {
  readonly root: HTMLElement;
  private readonly head: HTMLElement;
  private readonly axes: HTMLTableSectionElement;
  private readonly totals: HTMLElement;
  private readonly history: HTMLTableSectionElement;
  private shownKey = "";

  constructor() {
    this.head = h("p", { class: "seg-head", id: "metrics-head" }, "no segment yet");
    this.axes = h("tbody");
    this.totals = h("p", { class: "totals" });
    this.history = h("tbody");
    this.root = h(
      "section", { class: "panel metrics", id: "metrics-panel" },
      h("h2", {}, "Live metrics of the running segment"),
      this.head,
      h("div", { class: "table-wrap" }, h("table", { class: "grid metrics-table", id: "metrics-table" },
        h("thead", {}, h("tr", {}, ...AXIS_COLUMNS.map(([x, title]) => h("th", { title }, x)))),
        this.axes)),
      this.totals,
      h("h3", {}, "Finished segments"),
      h("div", { class: "table-wrap" }, h("table", { class: "grid metrics-table", id: "segments-table" },
        h("thead", {}, h("tr", {}, ...SEGMENT_COLUMNS.map(([x, title]) => h("th", { title }, x)))),
        this.history)),
    );
  }

  update(m: SegmentMetrics | null, finished: SegmentMetrics[]): void {
    if (m) {
      setText(this.head, `segment ${m.index} from t = ${fmtMetric(m.t_start_s, 2)} s, target (${m.target_deg.map((x) => fmtMetric(x, 1)).join(", ")})°; ` +
        `segment settled (2 %): ${m.settling_2pct_s === null ? (hasStep(m) ? "not yet" : "n/a, no step") : fmtMetric(m.settling_2pct_s, 3) + " s after the step"}`);
      const rows = (["roll", "pitch", "yaw"] as const).map((ax) => {
        const a = m.axes[ax];
        // Settling times count from the step (metrics.cpp).
        const rel = (x: number | null) => settleText(x, a.defined);
        return [ax, a.defined ? fmtMetric(a.step_deg, 1) : "–", fmtMetric(a.rise_s, 3), fmtMetric(a.overshoot_pct, 1), rel(a.settling_2pct_s), rel(a.settling_5pct_s), fmtMetric(a.iae_deg_s, 3), fmtMetric(a.steady_state_error_deg, 3)];
      });
      this.fillRows(this.axes, rows);
      setText(this.totals, `geodesic IAE ${fmtMetric(m.geodesic_iae_deg_s, 3)} ° s · final error ${fmtMetric(m.final_error_deg, 3)}° · energy ∫|τ|² ${fmtMetric(m.control_energy_N2m2s, 1)} N² m² s · ` +
        `peak |τ| ${fmtMetric(m.peak_torque_Nm, 1)} N m · saturated ${fmtMetric(100 * m.saturated_share, 1)} % · contact ${fmtMetric(100 * m.contact_share, 1)} %`);
    }
    const key = finished.map((f) => `${f.index}:${f.t_start_s}`).join(",");
    if (key !== this.shownKey) {
      this.shownKey = key;
      const rows = [...finished].reverse().map((f) => segmentRow(f, `${f.index} @${fmt(f.t_start_s, 1)} s`));
      this.fillRows(this.history, rows);
    }
  }

  private fillRows(body: HTMLTableSectionElement, rows: string[][]): void {
    while (body.rows.length > rows.length) body.deleteRow(-1);
    rows.forEach((cells, i) => {
      const tr = body.rows[i] ?? body.insertRow();
      cells.forEach((c, j) => {
        const td = tr.cells[j] ?? tr.insertCell();
        if (td.textContent !== c) td.textContent = c;
      });
    });
  }
}

// ---------------------------------------------------------------------------------------
/** Kept runs: overlay on the plots, pin, remove; keep the running one; export CSV. */
export class RunsPanel {
  readonly root: HTMLElement;
  private readonly list: HTMLElement;
  private shown = -1;
  private overlayKey = "";
  onOverlayChange: (runs: KeptRun[]) => void = () => {};

  constructor(private readonly tm: Telemetry, exportCsv: () => void) {
    this.list = h("ul", { class: "runs", id: "runs-list" });
    const keepRun = h("button", { type: "button", id: "keep-run" }, "Keep run so far");
    keepRun.addEventListener("click", () => this.tm.keepCurrent("run"));
    const keepSeg = h("button", { type: "button", id: "keep-segment" }, "Keep segment");
    keepSeg.addEventListener("click", () => this.tm.keepCurrent("segment"));
    const csv = h("button", { type: "button", id: "export-csv" }, "Export visible CSV");
    csv.addEventListener("click", exportCsv);
    this.root = h(
      "section", { class: "panel runs-panel", id: "runs-panel" },
      h("h2", {}, "Runs"),
      h("p", { class: "hint" }, "A reset, a schedule, a setpoint or a controller switch ends a run; the last six (and pinned ones) are kept at 100 Hz. Overlays are dashed, aligned on the run's start."),
      h("div", { class: "actions" }, keepRun, keepSeg, csv),
      this.list,
    );
  }

  /** Called per frame: rebuilds the list when the runs changed. */
  update(): void {
    if (this.shown === this.tm.runsVersion) return;
    this.shown = this.tm.runsVersion;
    // A run dropped to make room may have been overlaid.
    const overlaid = this.tm.runs.filter((x) => x.overlay);
    const key = overlaid.map((r) => r.id).join(",");
    if (key !== this.overlayKey) {
      this.overlayKey = key;
      this.onOverlayChange(overlaid);
    }
    this.list.replaceChildren(
      ...[...this.tm.runs].reverse().map((r) => {
        const ov = h("input", { type: "checkbox", title: "overlay on the plots", "aria-label": `overlay run ${r.id}` });
        ov.checked = r.overlay;
        ov.addEventListener("change", () => {
          r.overlay = ov.checked;
          this.tm.runsVersion++;
          this.update();
        });
        const pin = h("button", { type: "button", class: "icon", title: r.pinned ? "unpin" : "pin (never dropped)" }, r.pinned ? "★" : "☆");
        pin.addEventListener("click", () => {
          r.pinned = !r.pinned;
          this.tm.runsVersion++;
        });
        const del = h("button", { type: "button", class: "icon", title: "remove" }, "×");
        del.addEventListener("click", () => {
          this.tm.removeRun(r.id);
          this.update();
        });
        const dur = r.t.length ? r.t[r.t.length - 1] : 0;
        return h("li", { "data-run": r.id }, h("label", {}, ov, ` ${r.label}`), h("span", { class: "dim" }, ` ${dur.toFixed(1)} s`), pin, del);
      }),
    );
    if (!this.tm.runs.length) this.list.append(h("li", { class: "dim" }, "none yet"));
  }
}

// ---------------------------------------------------------------------------------------
interface ExperimentInfo {
  id: string;
  status: string;
  controller: string;
  scenario: string;
  li: HTMLElement;
  result: HTMLElement;
}

/** A scripted experiment (POST /api/experiments), its progress and metrics. */
export class ExperimentsPanel {
  readonly root: HTMLElement;
  private readonly scenario: HTMLSelectElement;
  private readonly controller: HTMLSelectElement;
  private readonly useGains: HTMLInputElement;
  private readonly usePlant: HTMLInputElement;
  private readonly overrides: HTMLTextAreaElement;
  private readonly list: HTMLElement;
  private readonly errors = new ErrorLine();
  private readonly mine = new Map<string, ExperimentInfo>();

  constructor(
    private readonly tm: Telemetry,
    private readonly liveGains: () => Record<string, Gains> | null,
    private readonly livePlant: () => Plant | null = () => null,
  ) {
    this.scenario = h("select", { id: "exp-scenario", "aria-label": "scenario" });
    this.controller = h("select", { id: "exp-controller", "aria-label": "controller" }, h("option", { value: "pid" }, "pid"), h("option", { value: "adaptive" }, "adaptive"));
    this.useGains = h("input", { type: "checkbox", id: "exp-live-gains" });
    // Off by default (issue 16): an experiment runs the scenario's gains unless asked, so that a
    // gain staged live (k_p = 99999) does not silently go into it. It shows the gains it ran with.
    this.useGains.checked = false;
    // Off by default: a scenario's plant is part of what it is (pool-realistic).
    this.usePlant = h("input", { type: "checkbox", id: "exp-live-plant" });
    this.overrides = h("textarea", { id: "exp-overrides", rows: 2, spellcheck: "false", placeholder: '{"controllers.pid.kp": [80, 80, 60]}', "aria-label": "overrides" });
    const launch = h("button", { type: "button", class: "primary", id: "exp-launch" }, "Launch");
    launch.addEventListener("click", () => void this.launch());
    this.list = h("ul", { class: "experiments", id: "exp-list" });
    this.root = h(
      "section", { class: "panel experiments-panel", id: "experiments-panel" },
      h("h2", {}, "Experiments"),
      h("p", { class: "hint" }, "Runs the whole scenario at full speed apart from the live simulation."),
      h("div", { class: "row" }, this.scenario, this.controller, h("label", { for: "exp-live-gains" }, this.useGains, " with the live gains"),
        h("label", { for: "exp-live-plant", title: "the live plant (the Plant panel) in place of the scenario's" }, this.usePlant, " and plant")),
      h("label", { for: "exp-overrides", class: "lbl" }, "overrides (JSON, path: value)"),
      this.overrides,
      h("div", { class: "actions" }, launch),
      this.errors.el,
      this.list,
    );
  }

  setScenarios(names: string[]): void {
    const cur = this.scenario.value;
    this.scenario.replaceChildren(...names.map((n) => h("option", { value: n }, n)));
    if (names.includes(cur)) this.scenario.value = cur;
  }

  private async launch(): Promise<void> {
    this.errors.clear();
    this.overrides.classList.remove("invalid");
    let extra: Record<string, unknown> = {};
    const text = this.overrides.value.trim();
    if (text) {
      try {
        const v = JSON.parse(text);
        if (typeof v !== "object" || v === null || Array.isArray(v)) throw new Error("not an object");
        extra = v as Record<string, unknown>;
      } catch (e) {
        this.overrides.classList.add("invalid");
        return this.errors.show(`overrides: ${(e as Error).message}; valid: a JSON object such as {"controllers.pid.kp": [80, 80, 60]}`);
      }
    }
    const controller = this.controller.value;
    const overrides: Record<string, unknown> = {};
    const g = this.liveGains();
    if (this.useGains.checked && g) {
      for (const [k, v] of Object.entries(g[controller] ?? {})) overrides[`controllers.${controller}.${k}`] = v;
    }
    const p = this.livePlant();
    if (this.usePlant.checked && p) Object.assign(overrides, livePlantOverrides(p));
    Object.assign(overrides, extra);
    try {
      const res = await api<{ id: string; status: string }>("POST", "/api/experiments", {
        scenario: this.scenario.value, controller, overrides, timeseries_rate_hz: 100,
      });
      this.add(res.id, res.status, controller, this.scenario.value);
      void this.poll(res.id);
    } catch (e) {
      const err = e as ApiError;
      if (err.field?.startsWith("overrides")) this.overrides.classList.add("invalid");
      this.errors.show(`refused${err.field ? ` (${err.field})` : ""}: ${err.message}`);
    }
  }

  private add(id: string, status: string, controller: string, scenario: string): void {
    const li = h("li", { "data-exp": id });
    const result = h("div", { class: "exp-result" });
    const info: ExperimentInfo = { id, status, controller, scenario, li, result };
    this.mine.set(id, info);
    this.list.prepend(li);
    while (this.list.childElementCount > 20) {
      const old = this.list.lastElementChild as HTMLElement;
      this.mine.delete(old.dataset.exp ?? "");
      old.remove();
    }
    this.render(info);
  }

  private render(x: ExperimentInfo): void {
    const head = h("div", { class: "exp-head" }, h("code", {}, x.id), ` ${x.scenario}, ${x.controller}: `, h("strong", { class: `st-${x.status}` }, x.status));
    x.li.replaceChildren(head, x.result);
  }

  /** An `experiment` event (ours or anyone's). */
  onEvent(id: string, status: string): void {
    const x = this.mine.get(id);
    if (!x) return;
    x.status = status;
    this.render(x);
    if (status !== "queued" && status !== "running") void this.fetchResult(x);
  }

  private async poll(id: string): Promise<void> {
    // Events say when it ends; polling covers a connection lost meanwhile.
    for (let i = 0; i < 600; i++) {
      const x = this.mine.get(id);
      if (!x || x.result.childElementCount) return;
      await new Promise((r) => setTimeout(r, i < 10 ? 300 : 2000));
      try {
        const j = await api<{ status: string }>("GET", `/api/experiments/${id}`);
        if (j.status !== x.status) this.onEvent(id, j.status);
        if (j.status !== "queued" && j.status !== "running") return;
      } catch {
        /* retried */
      }
    }
  }

  private fetching = new Set<string>();
  private async fetchResult(x: ExperimentInfo): Promise<void> {
    if (this.fetching.has(x.id) || x.result.childElementCount) return;
    this.fetching.add(x.id);
    try {
      const j = await api<{ status: string; error?: string | null; config?: { controllers?: Record<string, Record<string, unknown>> }; metrics?: { run: Record<string, unknown>; segments: SegmentMetrics[] }; engine?: Record<string, unknown> }>("GET", `/api/experiments/${x.id}`);
      if (!j.metrics) {
        x.result.replaceChildren(h("p", { class: "error-line shown" }, j.error ? String(j.error) : `no metrics (${j.status})`));
        return;
      }
      const run = j.metrics.run as Record<string, number | number[]>;
      const summary = h("p", { class: "totals" },
        `geodesic IAE ${fmtMetric(run.geodesic_iae_deg_s as number, 2)} ° s · energy ${fmtMetric(run.control_energy_N2m2s as number, 1)} N² m² s · peak |τ| ${fmtMetric(run.peak_torque_Nm as number, 1)} N m · ` +
        `saturated ${fmtMetric(100 * (run.saturated_share as number), 2)} % · max error ${fmtMetric(run.max_error_deg as number, 2)}°`);
      const body = h("tbody");
      for (const s of j.metrics.segments) body.append(h("tr", {}, ...segmentRow(s, String(s.index)).map((c) => h("td", {}, c))));
      const table = h("table", { class: "grid metrics-table" }, h("thead", {}, h("tr", {}, ...SEGMENT_COLUMNS.map(([c, title]) => h("th", { title }, c)))), body);
      const overlay = h("button", { type: "button", class: "exp-overlay" }, "Keep for overlay");
      overlay.addEventListener("click", () => void this.keep(x, overlay));
      const csv = h("a", { href: `/api/experiments/${x.id}/timeseries.csv`, download: `${x.id}.csv` }, "timeseries.csv");
      // The server reruns the experiment to draw its figures: a page of its own, in a new tab.
      const report = h("a", { href: reportPath(x.id), target: "_blank", rel: "noopener", class: "exp-report", title: "figures, scene snapshots and metrics (takes a few seconds)" }, "report");
      const ran = h("p", { class: "stamp dim exp-gains" }, `ran with ${gainsText(j.config?.controllers?.[x.controller] ?? null, STAMP_KEYS[x.controller])}`);
      x.result.replaceChildren(ran, summary, h("div", { class: "table-wrap" }, table), h("div", { class: "actions" }, overlay, csv, report));
    } catch (e) {
      x.result.replaceChildren(h("p", { class: "error-line shown" }, errorText(e)));
    } finally {
      this.fetching.delete(x.id);
    }
  }

  private async keep(x: ExperimentInfo, btn: HTMLButtonElement): Promise<void> {
    btn.disabled = true;
    try {
      const cols = parseCsv(await apiText(`/api/experiments/${x.id}/timeseries.csv`));
      const t = cols.get("t") ?? new Float64Array(0);
      const kept = new Map<Column, Float32Array>();
      for (const c of ["phi", "theta", "psi", "err_deg", "p", "q", "r", "tau_x", "tau_y", "tau_z"] as Column[]) {
        const v = cols.get(c);
        if (v) kept.set(c, Float32Array.from(v));
      }
      this.tm.addRun({ kind: "experiment", controller: x.controller, t0: 0, t1: t[t.length - 1] ?? 0, pinned: true, overlay: false, t, cols: kept, label: `experiment ${x.id} ${x.controller} ${x.scenario}` });
      btn.textContent = "kept (see Runs)";
    } catch (e) {
      btn.disabled = false;
      btn.textContent = `failed: ${errorText(e)}`;
    }
  }
}
