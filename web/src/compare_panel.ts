// The Compare panel (issue 16): the server's experiments (GET /api/experiments, filtered) and
// the kept runs of this browser, two or more chosen, compared per segment with deltas and the
// verdict of `auvtune compare`, their geodesic error overlaid, each stamped with its
// controller, gains and scenario.

import "./workflow.css";
import uPlot from "uplot";
import { api, apiText } from "./api";
import { ErrorLine, h } from "./dom";
import { cellText, fixed, gainsText, METRICS, segmentRows, STAMP_KEYS, verdict, type CompareRun } from "./compare";
import { parseCsv } from "./csv";
import type { KeptStore } from "./kept_store";
import type { SegmentMetrics } from "./protocol";

interface ExpListItem {
  id: string;
  status: string;
  scenario: string;
  controller: string;
  created: string;
}

interface ExpDetail {
  id: string;
  status: string;
  scenario: string;
  controller: string;
  config?: { controllers?: Record<string, Record<string, unknown>> };
  metrics?: { segments: SegmentMetrics[] };
}

const OVERLAY_COLUMNS = [
  { key: "err_deg", label: "geodesic error [deg]" },
  { key: "phi", label: "φ [deg]" },
  { key: "theta", label: "θ [deg]" },
  { key: "psi", label: "ψ [deg]" },
  { key: "tau_x", label: "τ_x [N m]" },
  { key: "tau_y", label: "τ_y [N m]" },
  { key: "tau_z", label: "τ_z [N m]" },
] as const;
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"];

export class ComparePanel {
  readonly root: HTMLElement;
  private readonly fScenario: HTMLSelectElement;
  private readonly fController: HTMLSelectElement;
  private readonly fStatus: HTMLSelectElement;
  private readonly fText: HTMLInputElement;
  private readonly expList: HTMLElement;
  private readonly keptList: HTMLElement;
  private readonly result: HTMLElement;
  private readonly compareBtn: HTMLButtonElement;
  private readonly errors = new ErrorLine();
  private experiments: ExpListItem[] = [];
  private readonly details = new Map<string, ExpDetail>();
  private readonly chosen = new Set<string>(); // "exp:ID", "kept:N"
  private keptVersion = -1;
  private plot: uPlot | null = null;
  private overlayCol: string = "err_deg";
  private lastRuns: CompareRun[] = [];

  constructor(private readonly kept: KeptStore) {
    this.fScenario = h("select", { id: "cmp-f-scenario", "aria-label": "filter by scenario" }, h("option", { value: "" }, "all scenarios"));
    this.fController = h("select", { id: "cmp-f-controller", "aria-label": "filter by controller" },
      h("option", { value: "" }, "both controllers"), h("option", { value: "pid" }, "pid"), h("option", { value: "adaptive" }, "adaptive"));
    this.fStatus = h("select", { id: "cmp-f-status", "aria-label": "filter by status" }, h("option", { value: "done" }, "done"), h("option", { value: "" }, "any status"));
    this.fText = h("input", { type: "search", id: "cmp-f-text", placeholder: "id contains", "aria-label": "filter by id" });
    for (const el of [this.fScenario, this.fController, this.fStatus]) el.addEventListener("change", () => this.renderList());
    this.fText.addEventListener("input", () => this.renderList());
    const refresh = h("button", { type: "button", id: "cmp-refresh" }, "Refresh");
    refresh.addEventListener("click", () => void this.refresh());
    this.expList = h("ul", { class: "pick-list", id: "cmp-exp-list" });
    this.keptList = h("ul", { class: "pick-list", id: "cmp-kept-list" });
    this.compareBtn = h("button", { type: "button", class: "primary", id: "cmp-go", disabled: true }, "Compare");
    this.compareBtn.addEventListener("click", () => void this.compare());
    this.result = h("div", { class: "cmp-result", id: "cmp-result" });
    this.root = h(
      "section", { class: "panel compare-panel", id: "compare-panel" },
      h("h2", {}, "Compare"),
      h("p", { class: "hint" }, "Choose two or more experiments or kept runs. Deltas are from the first chosen; the verdict is the one auvtune compare prints."),
      h("div", { class: "row" }, this.fScenario, this.fController, this.fStatus, this.fText, refresh),
      h("h3", {}, "Experiments on the server"),
      this.expList,
      h("h3", {}, "Kept runs (saved in this browser)"),
      this.keptList,
      h("div", { class: "actions" }, this.compareBtn, h("span", { class: "status", id: "cmp-status" })),
      this.errors.el,
      this.result,
    );
    setInterval(() => this.renderKept(), 500);
  }

  /** The list from the server (on load, on an experiment event, on Refresh). */
  async refresh(): Promise<void> {
    try {
      const j = await api<{ experiments: ExpListItem[] }>("GET", "/api/experiments");
      this.experiments = j.experiments;
      const scen = [...new Set(j.experiments.map((e) => e.scenario))].sort();
      const cur = this.fScenario.value;
      this.fScenario.replaceChildren(h("option", { value: "" }, "all scenarios"), ...scen.map((s) => h("option", { value: s }, s)));
      this.fScenario.value = scen.includes(cur) ? cur : "";
      this.renderList();
    } catch (e) {
      this.errors.show(`experiments: ${(e as Error).message}`);
    }
  }

  private async detail(id: string): Promise<ExpDetail> {
    const have = this.details.get(id);
    if (have && have.status !== "queued" && have.status !== "running") return have;
    const d = await api<ExpDetail>("GET", `/api/experiments/${id}`);
    this.details.set(id, d);
    return d;
  }

  private renderList(): void {
    const f = { s: this.fScenario.value, c: this.fController.value, st: this.fStatus.value, t: this.fText.value.trim() };
    const shown = [...this.experiments].reverse().filter((e) => (!f.s || e.scenario === f.s) && (!f.c || e.controller === f.c) && (!f.st || e.status === f.st) && (!f.t || e.id.includes(f.t))).slice(0, 30);
    this.expList.replaceChildren(...shown.map((e) => {
      const key = `exp:${e.id}`;
      const cb = h("input", { type: "checkbox", "data-key": key, "aria-label": `choose experiment ${e.id}` });
      cb.checked = this.chosen.has(key);
      cb.addEventListener("change", () => this.choose(key, cb.checked));
      const gains = h("div", { class: "stamp dim", "data-gains": e.id }, "gains …");
      // The gains it ran with come from its resolved config (GET /api/experiments/{id}).
      void this.detail(e.id).then((d) => gains.replaceChildren(gainsText(d.config?.controllers?.[d.controller] ?? null, STAMP_KEYS[d.controller]))).catch(() => gains.replaceChildren("gains unknown"));
      return h("li", { "data-exp": e.id }, h("label", {}, cb, " ", h("code", {}, e.id), ` ${e.scenario}, ${e.controller}, ${e.status}`), gains);
    }));
    if (!shown.length) this.expList.append(h("li", { class: "dim" }, this.experiments.length ? "none matches the filters" : "none yet (launch one in Experiments)"));
  }

  private renderKept(): void {
    const v = this.kept.version * 1000 + this.kept.list().length;
    if (v === this.keptVersion) return;
    this.keptVersion = v;
    const list = this.kept.list();
    for (const k of [...this.chosen]) if (k.startsWith("kept:") && !list.some((x) => `kept:${x.run.id}` === k)) this.chosen.delete(k);
    this.keptList.replaceChildren(...list.map(({ run, stamp }) => {
      const key = `kept:${run.id}`;
      const cb = h("input", { type: "checkbox", "data-key": key, "aria-label": `choose kept run ${run.id}` });
      cb.checked = this.chosen.has(key);
      cb.addEventListener("change", () => this.choose(key, cb.checked));
      return h("li", { "data-kept": run.id }, h("label", {}, cb, ` ${run.label} (${stamp.scenario}, ${stamp.segments.length} segments)`),
        h("div", { class: "stamp dim" }, gainsText(stamp.gains, STAMP_KEYS[stamp.controller])));
    }));
    if (!list.length) this.keptList.append(h("li", { class: "dim" }, this.kept.error || "none (Keep run or Keep segment in Runs; they stay until removed there)"));
    this.updateButton();
  }

  private choose(key: string, on: boolean): void {
    if (on) this.chosen.add(key);
    else this.chosen.delete(key);
    this.updateButton();
  }

  private updateButton(): void {
    this.compareBtn.disabled = this.chosen.size < 2;
    this.root.querySelector("#cmp-status")!.textContent = `${this.chosen.size} chosen`;
  }

  /** Chooses these experiments (for a script: the test, a link). */
  async compareExperiments(ids: string[]): Promise<void> {
    this.chosen.clear();
    for (const id of ids) this.chosen.add(`exp:${id}`);
    this.renderList();
    await this.compare();
  }

  private async runOf(key: string): Promise<CompareRun & { series: () => Promise<{ t: ArrayLike<number>; cols: Map<string, ArrayLike<number>> }> }> {
    if (key.startsWith("exp:")) {
      const id = key.slice(4);
      const d = await this.detail(id);
      if (!d.metrics) throw new Error(`experiment ${id} has no metrics (${d.status})`);
      return {
        key, label: `${id} ${d.controller}`, controller: d.controller, scenario: d.scenario,
        gains: d.config?.controllers?.[d.controller] ?? null, segments: d.metrics.segments,
        series: async () => {
          const cols = parseCsv(await apiText(`/api/experiments/${id}/timeseries.csv`));
          return { t: cols.get("t") ?? new Float64Array(0), cols };
        },
      };
    }
    const id = Number(key.slice(5));
    const k = this.kept.list().find((x) => x.run.id === id);
    if (!k) throw new Error(`kept run ${id} is gone`);
    return {
      key, label: `#${id} ${k.stamp.controller}`, controller: k.stamp.controller, scenario: k.stamp.scenario, gains: k.stamp.gains, segments: k.stamp.segments,
      series: async () => ({ t: k.run.t, cols: k.run.cols as Map<string, ArrayLike<number>> }),
    };
  }

  private async compare(): Promise<void> {
    this.errors.clear();
    let runs;
    try {
      runs = await Promise.all([...this.chosen].map((k) => this.runOf(k)));
    } catch (e) {
      return this.errors.show((e as Error).message);
    }
    if (runs.length < 2) return this.errors.show("choose at least two runs");
    this.lastRuns = runs;
    const stamps = h("ol", { class: "stamps", id: "cmp-stamps" }, ...runs.map((r, i) =>
      h("li", { "data-key": r.key }, h("span", { class: `swatch c${i % COLORS.length}` }, "■"), ` #${i + 1} ${r.label}: ${r.controller}, scenario ${r.scenario}`, h("div", { class: "stamp dim" }, gainsText(r.gains, STAMP_KEYS[r.controller])))));
    const verdicts = h("ul", { class: "verdicts", id: "cmp-verdict" }, ...runs.slice(1).map((r) =>
      h("li", { "data-pair": `${runs[0].key}|${r.key}` }, runs.length > 2 ? `#1 vs #${runs.indexOf(r) + 1}: ` : "", h("strong", {}, verdict(runs[0], r)))));
    const tables = segmentRows(runs).map((row) => {
      // Columns by the runs' numbers in the list above (the labels are too wide for a table).
      const head = h("tr", {}, h("th", {}, "metric"), ...runs.map((r, i) => h("th", { class: `c${i % COLORS.length}`, title: r.label }, `#${i + 1}`)),
        ...runs.slice(1).map((r, i) => h("th", { title: `${r.label} minus ${runs[0].label}` }, `Δ #${i + 2}`)));
      const body = METRICS.map((m) => h("tr", {},
        h("th", {}, `${m.label} [${m.unit}]`),
        ...row.cells[m.key].map((c, i) => h("td", { "data-run": runs[i].key, "data-seg": row.index, "data-metric": m.key, "data-value": typeof c.value === "number" ? String(c.value) : String(c.value) }, cellText(c.value, m.digits))),
        ...row.cells[m.key].slice(1).map((c) => {
          const cls = c.delta === null || c.delta === 0 ? "" : (c.delta < 0) === (m.better === "lower") ? "better" : "worse";
          return h("td", { class: `delta ${cls}` }, c.delta === null ? "–" : `${c.delta > 0 ? "+" : ""}${fixed(c.delta, m.digits)}`);
        })));
      return h("div", { class: "cmp-seg", "data-seg": row.index },
        h("h4", {}, `segment ${row.index} from t = ${row.t_start_s} s, target (${row.target_deg.map((x) => Number(x.toPrecision(6))).join(", ")})°`),
        h("div", { class: "table-wrap" }, h("table", { class: "grid cmp-table" }, h("thead", {}, head), h("tbody", {}, ...body))));
    });
    const colSel = h("select", { id: "cmp-overlay-col", "aria-label": "overlaid quantity" }, ...OVERLAY_COLUMNS.map((c) => h("option", { value: c.key }, c.label)));
    colSel.value = this.overlayCol;
    const plotBox = h("div", { class: "cmp-plot", id: "cmp-plot" });
    colSel.addEventListener("change", () => {
      this.overlayCol = colSel.value;
      void this.drawOverlay(plotBox);
    });
    this.result.replaceChildren(
      h("div", { class: "cmp-top" }, h("div", {}, stamps, verdicts), h("div", {}, h("div", { class: "row" }, h("label", { for: "cmp-overlay-col", class: "lbl" }, "overlay"), colSel), plotBox)),
      h("div", { class: "cmp-segs" }, ...tables));
    await this.drawOverlay(plotBox);
  }

  private async drawOverlay(box: HTMLElement): Promise<void> {
    const runs = this.lastRuns as (CompareRun & { series: () => Promise<{ t: ArrayLike<number>; cols: Map<string, ArrayLike<number>> }> })[];
    try {
      const all = await Promise.all(runs.map((r) => r.series()));
      // One x grid: the union of the runs' times, each run's value where it has a sample.
      const times = [...new Set(all.flatMap((s) => Array.from(s.t)))].sort((a, b) => a - b);
      const index = new Map(times.map((t, i) => [t, i]));
      const ys = all.map((s) => {
        const y: (number | null)[] = new Array(times.length).fill(null);
        const col = s.cols.get(this.overlayCol);
        if (col) for (let i = 0; i < s.t.length; i++) y[index.get(s.t[i])!] = Number.isFinite(col[i]) ? col[i] : null;
        return y;
      });
      this.plot?.destroy();
      const label = OVERLAY_COLUMNS.find((c) => c.key === this.overlayCol)?.label ?? this.overlayCol;
      this.plot = new uPlot({
        width: Math.max(320, Math.min(900, box.clientWidth || 640)), height: 200, legend: { show: true, live: false },
        scales: { x: { time: false } },
        axes: [{ label: "t [s] from the run's start" }, { label }],
        series: [{ label: "t" }, ...runs.map((r, i) => ({ label: r.label, stroke: COLORS[i % COLORS.length], width: 1.5, spanGaps: true }))],
      }, [times, ...ys] as uPlot.AlignedData, box);
    } catch (e) {
      box.replaceChildren(h("p", { class: "error-line shown" }, `overlay: ${(e as Error).message}`));
    }
  }

  /** For the tests: what the table shows. */
  view(): { key: string; seg: number; metric: string; text: string; value: string }[] {
    return Array.from(this.result.querySelectorAll<HTMLElement>("td[data-metric]")).map((td) => ({
      key: td.dataset.run!, seg: Number(td.dataset.seg), metric: td.dataset.metric!, text: td.textContent ?? "", value: td.dataset.value!,
    }));
  }
}
