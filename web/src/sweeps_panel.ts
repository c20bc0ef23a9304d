// The Sweeps panel (issue 16): a sweep from a shipped spec (config/sweeps/, read at build
// time), an uploaded one, or the small form; POST /api/sweeps; the `sweep` events' progress
// (bar, runs/s, ETA) and Cancel; once it ends, GET /api/sweeps/{id}: the best runs in the
// spec's ranking, summary.csv, a scatter of two metrics over every run, and on any row
// "apply these gains live" (through GainsGuard, like every gain change) or "run as experiment".

import "./workflow.css";
import { api, apiText } from "./api";
import { ErrorLine, fmt, h } from "./dom";
import type { GainsGuard } from "./presets_panel";
import { fmtDuration, type SweepProgress } from "./sweeps";
import {
  paramName, rowExperiment, rowGains, specFromForm, specRuns, summaryColumns, validateForm,
  type FormParam, type ResultLine, type SweepSpec,
} from "./sweep_spec";
import { GAIN_SPECS, parseNumber, type ControllerName, type Gains } from "./validate";

// A metric's path may wrap only after its dots and underscores (a zero-width space there): with
// wrapping anywhere, the table gave every column the width of one letter and its header row the
// whole height of the scrolling box, so the best runs were hidden below it.
const breakable = (path: string): string => path.replace(/([._])/g, "$1\u200b");

const SHIPPED = import.meta.glob("../../config/sweeps/*.json", { eager: true, import: "default" }) as Record<string, SweepSpec>;
export const SHIPPED_SPECS: { file: string; spec: SweepSpec }[] = Object.entries(SHIPPED)
  .map(([path, spec]) => ({ file: path.split("/").pop()!, spec }))
  .sort((a, b) => a.file.localeCompare(b.file));

interface SweepDoc {
  id: string;
  status: string;
  name: string;
  runs: number;
  error: string | null;
  spec: SweepSpec;
  progress: { done: number; total: number; runs_per_s: number; eta_s: number };
  summary: { runs: number; ok: number; diverged: number; invalid: number; rank_by: { metric: string; order: string }[]; best: ResultLine[] } | null;
}

interface FormRow {
  gain: HTMLSelectElement;
  axis: HTMLSelectElement;
  from: HTMLInputElement;
  to: HTMLInputElement;
  count: HTMLInputElement;
  log: HTMLInputElement;
  row: HTMLElement;
}

const ended = (s: string) => s !== "queued" && s !== "running";

export class SweepsPanel {
  readonly root: HTMLElement;
  private readonly source: HTMLSelectElement;
  private readonly upload: HTMLInputElement;
  private readonly specText: HTMLTextAreaElement;
  private readonly formBox: HTMLElement;
  private readonly fName: HTMLInputElement;
  private readonly fScenario: HTMLSelectElement;
  private readonly fController: HTMLSelectElement;
  private readonly fRows: FormRow[] = [];
  private readonly fRowsBox: HTMLElement;
  private readonly startBtn: HTMLButtonElement;
  private readonly cancelBtn: HTMLButtonElement;
  private readonly bar: HTMLProgressElement;
  private readonly progressText: HTMLElement;
  private readonly result: HTMLElement;
  private readonly errors = new ErrorLine();
  private readonly rowErrors = new ErrorLine();
  private current: string | null = null; // the sweep this panel follows
  private doc: SweepDoc | null = null;

  constructor(private readonly guard: GainsGuard, private readonly liveGains: () => Record<string, Gains> | null) {
    this.source = h("select", { id: "sweep-source", "aria-label": "spec source" },
      ...SHIPPED_SPECS.map((s) => h("option", { value: `shipped:${s.file}` }, `shipped: ${s.file}`)),
      h("option", { value: "form" }, "the form below"), h("option", { value: "upload" }, "an uploaded file"));
    this.upload = h("input", { type: "file", id: "sweep-upload", accept: ".json,application/json", "aria-label": "upload a sweep spec" });
    this.specText = h("textarea", { id: "sweep-spec", rows: 6, spellcheck: "false", "aria-label": "the spec to send" });
    this.fName = h("input", { type: "text", id: "sweep-f-name", value: "page-sweep", class: "short-text", "aria-label": "sweep name" });
    this.fScenario = h("select", { id: "sweep-f-scenario", "aria-label": "scenario" });
    this.fController = h("select", { id: "sweep-f-controller", "aria-label": "controller" }, h("option", { value: "pid" }, "pid"), h("option", { value: "adaptive" }, "adaptive"));
    this.fRowsBox = h("div", { class: "sweep-form-rows" });
    const addRow = h("button", { type: "button", id: "sweep-f-add" }, "Add gain");
    addRow.addEventListener("click", () => this.addFormRow());
    this.fController.addEventListener("change", () => {
      for (const r of this.fRows) this.fillGains(r);
      this.fromForm();
    });
    this.formBox = h("fieldset", { class: "sweep-form", id: "sweep-form" }, h("legend", {}, "form: gains, ranges, counts"),
      h("div", { class: "row" }, this.fName, this.fScenario, this.fController, addRow), this.fRowsBox);
    this.formBox.addEventListener("input", () => this.fromForm());
    this.formBox.addEventListener("change", () => this.fromForm());
    this.source.addEventListener("change", () => this.sourceChanged());
    this.upload.addEventListener("change", () => void this.readUpload());
    this.startBtn = h("button", { type: "button", class: "primary", id: "sweep-start" }, "Start sweep");
    this.startBtn.addEventListener("click", () => void this.start());
    this.cancelBtn = h("button", { type: "button", id: "sweep-cancel", disabled: true }, "Cancel");
    this.cancelBtn.addEventListener("click", () => void this.cancel());
    this.bar = h("progress", { id: "sweep-progress", max: 1, value: 0 });
    this.progressText = h("span", { class: "status", id: "sweep-progress-text" });
    this.result = h("div", { id: "sweep-result" });
    this.root = h(
      "section", { class: "panel sweeps-panel", id: "sweeps-panel" },
      h("h2", {}, "Sweeps"),
      h("p", { class: "hint" }, "Runs every point of a grid apart from the live simulation (config/sweeps/README.md). The spec below is what is sent; edit it freely."),
      h("div", { class: "row" }, h("label", { for: "sweep-source", class: "lbl" }, "spec from"), this.source, this.upload),
      this.formBox,
      this.specText,
      h("div", { class: "actions" }, this.startBtn, this.cancelBtn, this.bar, this.progressText),
      this.errors.el,
      this.result,
      this.rowErrors.el,
    );
    this.addFormRow("kp", 40, 160, 3, true);
    this.addFormRow("kd", 20, 50, 2, false);
    this.sourceChanged();
  }

  setScenarios(names: string[], current: string): void {
    this.fScenario.replaceChildren(...names.map((n) => h("option", { value: n }, n)));
    this.fScenario.value = names.includes(current) ? current : names[0] ?? "";
    if (this.source.value === "form") this.fromForm();
  }

  private addFormRow(gain = "kp", from = 40, to = 160, count = 3, log = false): void {
    const r: FormRow = {
      gain: h("select", { class: "sweep-f-gain", "aria-label": "gain" }),
      axis: h("select", { class: "sweep-f-axis", "aria-label": "axis" }),
      from: h("input", { type: "text", inputmode: "decimal", class: "num short sweep-f-from", value: String(from), "aria-label": "from" }),
      to: h("input", { type: "text", inputmode: "decimal", class: "num short sweep-f-to", value: String(to), "aria-label": "to" }),
      count: h("input", { type: "text", inputmode: "numeric", class: "num short sweep-f-count", value: String(count), "aria-label": "count" }),
      log: h("input", { type: "checkbox", class: "sweep-f-log", "aria-label": "log scale" }),
      row: h("div", { class: "row" }),
    };
    r.log.checked = log;
    this.fillGains(r, gain);
    r.gain.addEventListener("change", () => this.fillAxes(r));
    const del = h("button", { type: "button", class: "icon", "aria-label": "remove this gain", title: "remove" }, "×");
    del.addEventListener("click", () => {
      this.fRows.splice(this.fRows.indexOf(r), 1);
      r.row.remove();
      this.fromForm();
    });
    r.row.append(r.gain, r.axis, "from", r.from, "to", r.to, "count", r.count, h("label", {}, r.log, " log"), del);
    this.fRows.push(r);
    this.fRowsBox.append(r.row);
  }

  private fillGains(r: FormRow, want?: string): void {
    const c = this.fController.value as ControllerName;
    const keys = GAIN_SPECS[c].vecs.map((v) => v.key);
    const cur = want ?? r.gain.value;
    r.gain.replaceChildren(...GAIN_SPECS[c].vecs.map((v) => h("option", { value: v.key }, v.label)));
    r.gain.value = keys.includes(cur) ? cur : keys[0];
    this.fillAxes(r);
  }

  private fillAxes(r: FormRow): void {
    const spec = GAIN_SPECS[this.fController.value as ControllerName].vecs.find((v) => v.key === r.gain.value)!;
    r.axis.replaceChildren(h("option", { value: "all" }, "all axes"), ...spec.parts.map((p, i) => h("option", { value: String(i) }, p)));
  }

  private sourceChanged(): void {
    const v = this.source.value;
    this.formBox.classList.toggle("hidden", v !== "form");
    this.upload.classList.toggle("hidden", v !== "upload");
    // The form's errors and its disabled Start belong to the form.
    this.errors.clear();
    this.startBtn.disabled = false;
    if (v.startsWith("shipped:")) {
      const s = SHIPPED_SPECS.find((x) => `shipped:${x.file}` === v);
      if (s) this.setSpec(s.spec);
    } else if (v === "form") this.fromForm();
  }

  private setSpec(s: SweepSpec): void {
    this.specText.value = JSON.stringify(s, null, 1);
    this.specText.classList.remove("invalid");
    const n = specRuns(s);
    this.progressText.textContent = n !== null ? `${n} runs` : "";
  }

  private fromForm(): void {
    if (this.source.value !== "form") return;
    for (const r of this.fRows) for (const el of [r.from, r.to, r.count]) el.classList.remove("invalid");
    const params: FormParam[] = this.fRows.map((r) => ({
      gain: r.gain.value, axis: r.axis.value === "all" ? "all" : Number(r.axis.value),
      from: parseNumber(r.from.value), to: parseNumber(r.to.value), count: parseNumber(r.count.value), scale: r.log.checked ? "log" : "linear",
    }));
    const form = { name: this.fName.value.trim(), scenario: this.fScenario.value, controller: this.fController.value as ControllerName, params };
    const errs = validateForm(form);
    for (const e of errs) {
      const m = /^params\[(\d+)\]\.(from|to|count)/.exec(e.field);
      if (m) this.fRows[Number(m[1])]?.[m[2] as "from" | "to" | "count"].classList.add("invalid");
    }
    if (errs.length) {
      this.errors.show(errs.map((e) => e.message).join("\n"));
      this.startBtn.disabled = true;
      return;
    }
    this.errors.clear();
    this.startBtn.disabled = false;
    this.setSpec(specFromForm(form));
  }

  private async readUpload(): Promise<void> {
    const f = this.upload.files?.[0];
    if (!f) return;
    try {
      const s = JSON.parse(await f.text());
      if (typeof s !== "object" || s === null || Array.isArray(s)) throw new Error("not a JSON object");
      this.setSpec(s as SweepSpec);
      this.errors.clear();
    } catch (e) {
      this.errors.show(`${f.name}: ${(e as Error).message}; valid: a sweep spec (config/sweeps/README.md)`);
    }
  }

  private async start(): Promise<void> {
    this.errors.clear();
    this.specText.classList.remove("invalid");
    let spec: SweepSpec;
    try {
      spec = JSON.parse(this.specText.value);
      if (typeof spec !== "object" || spec === null || Array.isArray(spec)) throw new Error("not a JSON object");
    } catch (e) {
      this.specText.classList.add("invalid");
      return this.errors.show(`spec: ${(e as Error).message}; valid: a JSON object (config/sweeps/README.md)`);
    }
    try {
      const res = await api<{ id: string; status: string; runs: number }>("POST", "/api/sweeps", { spec });
      this.current = res.id;
      this.doc = null;
      this.result.replaceChildren();
      this.cancelBtn.disabled = false;
      this.show({ id: res.id, status: res.status, done: 0, total: res.runs, runs_per_s: 0, eta_s: 0 });
    } catch (e) {
      const f = (e as { field?: string }).field;
      this.specText.classList.add("invalid");
      this.errors.show(`refused${f ? ` (${f})` : ""}: ${(e as Error).message}`);
    }
  }

  private async cancel(): Promise<void> {
    if (!this.current) return;
    try {
      await api("POST", `/api/sweeps/${this.current}/cancel`);
      this.progressText.textContent += " · cancelling…";
    } catch (e) {
      this.errors.show(`cancel: ${(e as Error).message}`);
    }
  }

  /** A `sweep` event (any sweep; the panel follows the one it started, else the latest). */
  onEvent(p: SweepProgress): void {
    if (this.current && p.id !== this.current && !ended(this.doc?.status ?? "running")) return;
    if (p.id !== this.current) {
      this.current = p.id;
      this.doc = null;
    }
    this.show(p);
  }

  private show(p: SweepProgress): void {
    this.bar.max = Math.max(1, p.total);
    this.bar.value = p.done;
    const speed = p.runs_per_s > 0 && !ended(p.status) ? ` · ${fmt(p.runs_per_s, 1)} runs/s · ETA ${fmtDuration(p.eta_s)}` : "";
    this.progressText.textContent = `sweep ${p.id} ${p.status}: ${p.done}/${p.total} runs${speed}`;
    this.progressText.dataset.status = p.status;
    this.cancelBtn.disabled = ended(p.status);
    if (ended(p.status)) void this.fetchResult(p.id);
  }

  private async fetchResult(id: string): Promise<void> {
    if (this.doc?.id === id && ended(this.doc.status)) return;
    try {
      const d = await api<SweepDoc>("GET", `/api/sweeps/${id}`);
      if (id !== this.current) return; // another sweep started meanwhile
      this.doc = d;
      this.renderResult(d);
    } catch (e) {
      this.result.replaceChildren(h("p", { class: "error-line shown" }, `sweep ${id}: ${(e as Error).message}`));
    }
  }

  private renderResult(d: SweepDoc): void {
    const s = d.summary;
    if (!s || !s.best.length) {
      this.result.replaceChildren(h("p", { class: "dim" }, d.error ? `sweep ${d.id}: ${d.error}` : `sweep ${d.id} ${d.status}: no finished run to rank`));
      return;
    }
    const params = (d.spec.parameters ?? []).map(paramName);
    const rankKeys = s.rank_by.map((r) => r.metric);
    const metricKeys = [...rankKeys, ...Object.keys(s.best[0].metrics).filter((k) => !rankKeys.includes(k))].slice(0, 6);
    const head = h("tr", {}, h("th", {}, "#"), h("th", {}, "run"), ...params.map((p) => h("th", {}, breakable(p.replace(/^controllers\./, "")))),
      ...metricKeys.map((m) => h("th", { title: rankKeys.includes(m) ? `ranked by: ${s.rank_by.find((r) => r.metric === m)!.order}` : "" }, `${breakable(m)}${rankKeys.includes(m) ? (s.rank_by.find((r) => r.metric === m)!.order === "max" ? " ↓" : " ↑") : ""}`)),
      h("th", {}, ""));
    const rows = s.best.map((line, rank) => {
      const apply = h("button", { type: "button", class: "sweep-apply", "data-index": line.index, title: "apply these gains to the live simulation (asks first if they are far off)" }, "Apply live");
      apply.addEventListener("click", () => void this.applyRow(d.spec, line));
      const exp = h("button", { type: "button", class: "sweep-exp", "data-index": line.index, title: "run the scenario with this run's values as an experiment (then in Compare)" }, "Run as experiment");
      exp.addEventListener("click", () => void this.runRow(d.spec, line, exp));
      const show = (v: unknown) => (Array.isArray(v) ? `[${v.map((x) => fmt(x as number, 4)).join(", ")}]` : typeof v === "number" ? fmt(v, 4) : String(v));
      return h("tr", { "data-index": line.index }, h("td", {}, String(rank + 1)), h("td", {}, String(line.index)),
        ...params.map((p) => h("td", {}, show(line.parameters[p]))),
        ...metricKeys.map((m) => h("td", {}, line.metrics[m] === null || line.metrics[m] === undefined ? "–" : fmt(line.metrics[m], 4))),
        h("td", { class: "row-actions" }, apply, exp));
    });
    const csv = h("a", { href: `/api/sweeps/${d.id}/summary.csv`, download: `${d.id}-summary.csv`, id: "sweep-summary-csv" }, "summary.csv");
    const counts = h("p", { class: "totals" }, `${d.name} (${d.id}), ${d.status}: ${s.runs} runs, ${s.ok} ok, ${s.diverged} diverged, ${s.invalid} invalid; ranked by ${s.rank_by.map((r) => `${r.metric} (${r.order})`).join(", then ")} · `, csv);
    const all = Object.keys(s.best[0].metrics);
    const xSel = h("select", { id: "sweep-scatter-x", "aria-label": "scatter x metric" }, ...all.map((m) => h("option", { value: m }, m)));
    const ySel = h("select", { id: "sweep-scatter-y", "aria-label": "scatter y metric" }, ...all.map((m) => h("option", { value: m }, m)));
    xSel.value = all.find((m) => m === "run.peak_torque_Nm") ?? all[0];
    ySel.value = all.find((m) => m === "run.geodesic_iae_deg_s") ?? all[Math.min(1, all.length - 1)];
    const canvas = h("canvas", { id: "sweep-scatter", width: 520, height: 300, "aria-label": "scatter of two metrics over every run" });
    const note = h("span", { class: "dim", id: "sweep-scatter-note" });
    const draw = () => void this.drawScatter(d, xSel.value, ySel.value, canvas, note, new Set(s.best.map((b) => b.index)));
    xSel.addEventListener("change", draw);
    ySel.addEventListener("change", draw);
    this.result.replaceChildren(counts,
      h("div", { class: "table-wrap" }, h("table", { class: "grid", id: "sweep-best", "data-sweep": d.id }, h("thead", {}, head), h("tbody", {}, ...rows))),
      h("div", { class: "row" }, h("span", { class: "lbl" }, "scatter"), xSel, "against", ySel, note), canvas);
    draw();
  }

  private async drawScatter(d: SweepDoc, xm: string, ym: string, canvas: HTMLCanvasElement, note: HTMLElement, best: Set<number>): Promise<void> {
    let cols;
    try {
      cols = summaryColumns(await apiText(`/api/sweeps/${d.id}/summary.csv`));
    } catch (e) {
      note.textContent = `summary.csv: ${(e as Error).message}`;
      return;
    }
    const xs = cols.column(xm), ys = cols.column(ym), idx = cols.column("index");
    const pts = xs.map((x, i) => ({ x, y: ys[i], best: best.has(idx[i] ?? -1) })).filter((p): p is { x: number; y: number; best: boolean } => p.x !== null && p.y !== null);
    note.textContent = `${pts.length} of ${xs.length} runs have both (filled: the best runs)`;
    const ctx = canvas.getContext("2d");
    if (!ctx) return;
    const W = canvas.width, H = canvas.height, L = 64, B = 36, T = 10, R = 10;
    ctx.clearRect(0, 0, W, H);
    const css = getComputedStyle(canvas);
    ctx.fillStyle = ctx.strokeStyle = css.color || "#222";
    ctx.font = "11px sans-serif";
    if (!pts.length) return;
    const span = (v: number[]) => {
      let lo = Math.min(...v), hi = Math.max(...v);
      if (lo === hi) [lo, hi] = [lo - 1, hi + 1];
      return [lo, hi];
    };
    const [x0, x1] = span(pts.map((p) => p.x)), [y0, y1] = span(pts.map((p) => p.y));
    const px = (x: number) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
    const py = (y: number) => H - B - ((y - y0) / (y1 - y0)) * (H - B - T);
    ctx.strokeRect(L, T, W - L - R, H - B - T);
    for (const [v, at] of [[x0, L], [x1, W - R]] as const) ctx.fillText(fmt(v, 3), Math.min(at, W - 50), H - B + 14);
    for (const [v, at] of [[y0, H - B], [y1, T + 10]] as const) ctx.fillText(fmt(v, 3), 2, at);
    ctx.fillText(xm, L + 4, H - 6);
    ctx.save();
    ctx.translate(12, H - B - 4);
    ctx.rotate(-Math.PI / 2);
    ctx.fillText(ym, 0, 0);
    ctx.restore();
    for (const p of pts) {
      ctx.beginPath();
      ctx.arc(px(p.x), py(p.y), p.best ? 4 : 2.5, 0, 2 * Math.PI);
      ctx.strokeStyle = p.best ? "#d62728" : "#1f77b4";
      ctx.fillStyle = ctx.strokeStyle;
      if (p.best) ctx.fill();
      else ctx.stroke();
    }
  }

  private async applyRow(spec: SweepSpec, line: ResultLine): Promise<void> {
    this.rowErrors.clear();
    const c = (line.parameters.controller ?? spec.controller ?? "pid") === "adaptive" ? "adaptive" : "pid";
    const base = this.liveGains()?.[c];
    if (!base) return this.rowErrors.show("no live gains yet (not connected)");
    const { controller, gains, changed, other } = rowGains(spec, line, base);
    if (!changed.length) return this.rowErrors.show(`run ${line.index} changes no ${controller} gain (${other.join(", ") || "nothing"}): nothing to apply`);
    try {
      const ack = await this.guard.apply(controller, gains, `sweep ${this.doc?.id ?? ""} run ${line.index}`);
      this.progressText.textContent = ack
        ? `run ${line.index}'s ${controller} gains applied at t = ${(ack.t ?? 0).toFixed(2)} s${other.length ? ` (not live: ${other.join(", ")})` : ""}`
        : "not sent: cancelled";
    } catch (e) {
      this.rowErrors.show(`refused: ${(e as Error).message}`);
    }
  }

  private async runRow(spec: SweepSpec, line: ResultLine, btn: HTMLButtonElement): Promise<void> {
    this.rowErrors.clear();
    const c = (line.parameters.controller ?? spec.controller ?? "pid") === "adaptive" ? "adaptive" : "pid";
    const base = this.liveGains()?.[c] ?? {};
    const req = rowExperiment(spec, line, base);
    if (req.skipped.length) return this.rowErrors.show(`run ${line.index} drew ${req.skipped.join(", ")} as relative factors: it cannot be rerun as an experiment`);
    try {
      const res = await api<{ id: string }>("POST", "/api/experiments", { scenario: req.scenario, controller: req.controller, overrides: req.overrides, timeseries_rate_hz: 100 });
      btn.textContent = `experiment ${res.id} (see Compare)`;
      btn.dataset.experiment = res.id;
      this.onExperiment(res.id);
    } catch (e) {
      const f = (e as { field?: string }).field;
      this.rowErrors.show(`refused${f ? ` (${f})` : ""}: ${(e as Error).message}`);
    }
  }

  onExperiment: (id: string) => void = () => {};
}
