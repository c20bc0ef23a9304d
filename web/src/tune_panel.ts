// The Tune panel (issue 13): which gains of which controller to tune within which bounds, on
// which scenarios, for which objective preset and budget; POST /api/tunes, then the `tune`
// events' progress, the convergence plot and the best gains so far from GET /api/tunes/{id};
// cancel; and "apply to the live simulation" through the live gains command (set_gains), the
// same one the gains panels send, so that the live metrics show the tuned gains at work.

import uPlot from "uplot";
import { api, type ApiError } from "./api";
import { ErrorLine, fmt, h, setText } from "./dom";
import type { CommandError } from "./connection";
import type { Ack } from "./protocol";
import { fmtDuration } from "./sweeps";
import {
  buildSpec, convergenceData, formFieldOf, gainsOfParameters, OBJECTIVES, TUNABLE_GAINS, tuneEnded,
  type GainRow, type TuneController, type TuneProgress,
} from "./tune";

interface TuneCandidate {
  objective: number | null;
  parameters: Record<string, number | number[]>;
  set: string[];
  position?: number;
}

interface TuneDoc {
  id: string;
  status: string;
  controller: string;
  budget: number;
  error: string | null;
  progress: { done: number; total: number; evals_per_s: number; eta_s: number };
  best: TuneCandidate | null;
  start: TuneCandidate | null;
  convergence: { n: number[]; objective: (number | null)[]; best_so_far: (number | null)[] } | null;
}

type Send = (type: string, body?: Record<string, unknown>) => Promise<Ack>;

interface GainInputs {
  tune: HTMLInputElement;
  min: HTMLInputElement;
  max: HTMLInputElement;
  perAxis: HTMLInputElement;
  log: HTMLInputElement;
  row: HTMLElement;
}

function numIn(id: string, value: number, label: string, cls = "num"): HTMLInputElement {
  const el = h("input", { type: "text", inputmode: "decimal", id, class: cls, "aria-label": label, autocomplete: "off", spellcheck: "false" });
  el.value = String(value);
  return el;
}

function showValue(v: number | number[]): string {
  return Array.isArray(v) ? v.map((x) => fmt(x, 3)).join(", ") : fmt(v, 3);
}

export class TunePanel {
  readonly root: HTMLElement;
  private readonly controller: HTMLSelectElement;
  private readonly gainsBox: HTMLElement;
  private gainInputs = new Map<string, GainInputs>();
  private readonly scenarioBox: HTMLElement;
  private readonly objective: HTMLSelectElement;
  private readonly budget: HTMLInputElement;
  private readonly seed: HTMLInputElement;
  private readonly duration: HTMLInputElement;
  private readonly startBtn: HTMLButtonElement;
  private readonly cancelBtn: HTMLButtonElement;
  private readonly applyBtn: HTMLButtonElement;
  private readonly restart: HTMLInputElement;
  private readonly status: HTMLElement;
  private readonly applyStatus: HTMLElement;
  private readonly plotHost: HTMLElement;
  private readonly bestBox: HTMLElement;
  private readonly errors = new ErrorLine();
  private plot: uPlot | null = null;
  private id: string | null = null; // the tune this panel started (or last showed)
  private doc: TuneDoc | null = null;
  private fetching = false;
  private refetch = false;
  private refetchFinal = false;

  constructor(
    private readonly send: Send,
    private readonly liveController: () => string,
    private readonly scenarioSchedule: () => readonly { t: number }[] | undefined,
    // The page's safety net for gains (issue 16, presets_panel.ts GainsGuard): asked before
    // anything is sent (the reset too), and told what the gains were, for Undo.
    private readonly guard?: {
      confirm: (c: "pid" | "adaptive", g: Record<string, number[] | string>) => Promise<boolean>;
      applied: (c: "pid" | "adaptive", before: Record<string, number[] | string> | undefined, what: string) => void;
      before: (c: "pid" | "adaptive") => Record<string, number[] | string> | undefined;
    },
  ) {
    this.controller = h("select", { id: "tune-controller", "aria-label": "controller to tune" },
      h("option", { value: "pid" }, "intrinsic PID"), h("option", { value: "adaptive" }, "adaptive"));
    this.controller.addEventListener("change", () => this.buildGainRows());
    this.gainsBox = h("div", { class: "tune-gains", id: "tune-gains" });
    this.scenarioBox = h("div", { class: "tune-scenarios", id: "tune-scenarios", role: "group", "aria-label": "scenarios" });
    this.objective = h("select", { id: "tune-objective", "aria-label": "objective" },
      ...Object.entries(OBJECTIVES).map(([k, o]) => h("option", { value: k }, o.label)));
    this.budget = numIn("tune-budget", 100, "budget (evaluations)", "num short");
    this.seed = numIn("tune-seed", 1, "seed", "num short");
    this.duration = h("input", { type: "text", inputmode: "decimal", id: "tune-duration", class: "num short", "aria-label": "scenario duration", placeholder: "theirs", autocomplete: "off" });
    this.startBtn = h("button", { type: "button", class: "primary", id: "tune-start" }, "Start tune");
    this.cancelBtn = h("button", { type: "button", id: "tune-cancel", disabled: true }, "Cancel");
    this.applyBtn = h("button", { type: "button", class: "primary", id: "tune-apply", disabled: true }, "Apply to the live simulation");
    this.restart = h("input", { type: "checkbox", id: "tune-restart" });
    this.restart.checked = true;
    this.status = h("span", { class: "status", id: "tune-status", role: "status" });
    this.applyStatus = h("span", { class: "status", id: "tune-apply-status", role: "status" });
    this.plotHost = h("div", { class: "tune-plot", id: "tune-plot", "aria-label": "convergence: objective per evaluation and best so far" });
    this.bestBox = h("div", { class: "tune-best", id: "tune-best" });
    this.startBtn.addEventListener("click", () => void this.start());
    this.cancelBtn.addEventListener("click", () => void this.cancel());
    this.applyBtn.addEventListener("click", () => void this.apply());

    this.root = h(
      "section", { class: "panel tune", id: "tune-panel" },
      h("h2", {}, "Tune"),
      h("p", { class: "hint" }, "Finds the gains that minimise the objective on the scenarios (NLopt, on the server at low priority; the live simulation keeps real time)."),
      h("div", { class: "row" }, h("label", { for: "tune-controller", class: "lbl" }, "controller"), this.controller),
      this.gainsBox,
      h("div", { class: "row" }, h("span", { class: "lbl" }, "scenarios"), this.scenarioBox),
      h("div", { class: "row" }, h("label", { for: "tune-objective", class: "lbl" }, "objective"), this.objective),
      h("div", { class: "row" },
        h("label", { for: "tune-budget", class: "lbl" }, "budget"), this.budget,
        h("label", { for: "tune-seed", class: "lbl" }, "seed"), this.seed,
        h("label", { for: "tune-duration", class: "lbl", title: "a quick tune on the first seconds only: scenario.duration for every scenario, with the live scenario's schedule rows before it; empty keeps each scenario's own" }, "first [s]"), this.duration),
      h("div", { class: "actions" }, this.startBtn, this.cancelBtn, this.status),
      this.errors.el,
      this.plotHost,
      this.bestBox,
      h("div", { class: "actions" }, this.applyBtn,
        h("label", { for: "tune-restart", title: "reset the live simulation first, so that the metrics cover the whole scenario with the tuned gains" }, this.restart, " restart the scenario"),
        this.applyStatus),
    );
    this.buildGainRows();
    this.renderBest();
  }

  private get ctrl(): TuneController {
    return this.controller.value as TuneController;
  }

  private buildGainRows(): void {
    this.gainInputs.clear();
    const head = h("div", { class: "tune-gain head" }, h("span", {}, "tune"), h("span", {}, "min"), h("span", {}, "max"),
      h("span", { title: "three values (one per axis) or one for all" }, "per axis"), h("span", { title: "search on a log scale" }, "log"));
    const rows = TUNABLE_GAINS[this.ctrl].map((g) => {
      const id = `tune-${g.key}`;
      const tune = h("input", { type: "checkbox", id: `${id}-tune`, "aria-label": `tune ${g.label}` });
      tune.checked = g.tune;
      const min = numIn(`${id}-min`, g.min, `${g.label} min`);
      const max = numIn(`${id}-max`, g.max, `${g.label} max`);
      const perAxis = h("input", { type: "checkbox", id: `${id}-axis`, "aria-label": `${g.label} per axis` });
      const log = h("input", { type: "checkbox", id: `${id}-log`, "aria-label": `${g.label} log scale` });
      log.checked = true;
      const row = h("div", { class: "tune-gain", "data-key": g.key },
        h("label", { for: `${id}-tune` }, tune, ` ${g.label}`), min, max, perAxis, log);
      const sync = () => row.classList.toggle("off", !tune.checked);
      tune.addEventListener("change", sync);
      sync();
      this.gainInputs.set(g.key, { tune, min, max, perAxis, log, row });
      return row;
    });
    this.gainsBox.replaceChildren(head, ...rows);
  }

  /** The server's scenario names (hello); the live one ticked at first. */
  setScenarios(names: string[], live: string): void {
    const was = new Set([...this.scenarioBox.querySelectorAll<HTMLInputElement>("input:checked")].map((c) => c.value));
    this.scenarioBox.replaceChildren(...names.map((n) => {
      const cb = h("input", { type: "checkbox", id: `tune-scn-${n}`, value: n });
      cb.checked = was.size ? was.has(n) : n === live;
      return h("label", { for: `tune-scn-${n}` }, cb, ` ${n}`);
    }));
  }

  private markField(key: string | null): void {
    for (const el of this.root.querySelectorAll(".invalid")) el.classList.remove("invalid");
    if (!key) return;
    const [gain, part] = key.split(".");
    const g = this.gainInputs.get(gain);
    const el = g
      ? part === "min" ? g.min : part === "max" ? g.max : part === "per_axis" ? g.perAxis : part === "log" ? g.log : g.row
      : key === "budget" ? this.budget : key === "seed" ? this.seed : key === "duration" ? this.duration : key === "scenarios" ? this.scenarioBox : null;
    el?.classList.add("invalid");
  }

  private async start(): Promise<void> {
    this.errors.clear();
    this.markField(null);
    const gains: GainRow[] = [];
    for (const [key, g] of this.gainInputs) {
      if (!g.tune.checked) continue;
      // Sent as typed (Number("") is 0, "abc" is NaN → null): the server says what is wrong.
      gains.push({ key, min: Number(g.min.value), max: Number(g.max.value), perAxis: g.perAxis.checked, log: g.log.checked });
    }
    if (!gains.length) return this.errors.show("tick at least one gain to tune");
    const scenarios = [...this.scenarioBox.querySelectorAll<HTMLInputElement>("input:checked")].map((c) => c.value);
    if (!scenarios.length) {
      this.markField("scenarios");
      return this.errors.show("tick at least one scenario");
    }
    const d = this.duration.value.trim();
    const spec = buildSpec({
      controller: this.ctrl, gains, scenarios, objective: this.objective.value,
      budget: Number(this.budget.value), seed: Number(this.seed.value), duration_s: d === "" ? null : Number(d),
      schedule: this.scenarioSchedule(),
    });
    this.startBtn.disabled = true;
    try {
      const r = await api<{ id: string; status: string; budget: number }>("POST", "/api/tunes", { spec });
      this.id = r.id;
      this.doc = null;
      this.plot?.destroy();
      this.plot = null;
      this.renderBest();
      setText(this.status, `tune ${r.id} queued: 0/${r.budget} evaluations`);
      this.cancelBtn.disabled = false;
      void this.refresh();
    } catch (e) {
      const err = e as ApiError;
      this.markField(formFieldOf(err.field, gains));
      this.errors.show(`refused${err.field ? ` (${err.field})` : ""}: ${err.message}`);
      this.startBtn.disabled = false;
    }
  }

  private async cancel(): Promise<void> {
    if (!this.id) return;
    try {
      await api("POST", `/api/tunes/${this.id}/cancel`);
      setText(this.status, `tune ${this.id}: cancelling…`);
    } catch (e) {
      this.errors.show(`cancel: ${(e as Error).message}`);
    }
  }

  /** A `tune` event from the server: this panel's tune's progress. */
  onEvent(p: TuneProgress): void {
    if (p.id !== this.id) return;
    const best = p.best !== null ? ` · best ${fmt(p.best, 4)}` : "";
    const speed = p.status === "running" && p.evals_per_s > 0 ? ` · ${fmt(p.evals_per_s, 1)} evals/s · ETA ${fmtDuration(p.eta_s)}` : "";
    setText(this.status, `tune ${p.id} ${p.status}: ${p.done}/${p.total} evaluations${best}${speed}`);
    const ended = tuneEnded(p.status);
    if (ended) {
      this.cancelBtn.disabled = true;
      this.startBtn.disabled = false;
    }
    void this.refresh(ended);
  }

  /** GET /api/tunes/{id}: the plot and the best so far. One request at a time; the last wins. */
  private async refresh(final = false): Promise<void> {
    if (!this.id) return;
    if (this.fetching) {
      // Asked during a fetch: one more fetch after it, keeping whether this one was the last.
      this.refetch = true;
      this.refetchFinal ||= final;
      return;
    }
    this.fetching = true;
    try {
      const id = this.id;
      const doc = await api<TuneDoc>("GET", `/api/tunes/${id}`);
      if (id !== this.id) return;
      this.doc = doc;
      this.drawPlot();
      this.renderBest();
      if (tuneEnded(doc.status)) {
        this.cancelBtn.disabled = true;
        this.startBtn.disabled = false;
        if (doc.error) this.errors.show(`tune ${doc.status}: ${doc.error}`);
      }
    } catch (e) {
      this.errors.show(`tune: ${(e as Error).message}`);
    } finally {
      this.fetching = false;
      if (this.refetch) {
        const last = this.refetchFinal;
        this.refetch = this.refetchFinal = false;
        void this.refresh(last);
      } else if (final && !tuneEnded(this.doc?.status ?? "")) {
        // The tune's end event came before the server's document says so: look again shortly.
        setTimeout(() => void this.refresh(true), 200);
      }
    }
  }

  private drawPlot(): void {
    const data = convergenceData(this.doc?.convergence ?? null);
    if (!this.plot) {
      const width = Math.max(300, this.plotHost.clientWidth || 400);
      this.plot = new uPlot({
        width, height: 170,
        legend: { show: true },
        series: [
          { label: "evaluation" },
          { label: "objective", stroke: "#9aa4b1", width: 0, points: { show: true, size: 4, fill: "#9aa4b1", stroke: "#9aa4b1" } },
          { label: "best so far", stroke: "#1f6fd1", width: 2, points: { show: false } },
        ],
        scales: { x: { time: false }, y: { distr: 3 } }, // log: the penalties sit decades above a good cost
        axes: [
          { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 28, label: "evaluation", labelSize: 14 },
          { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 52, label: "objective", labelSize: 14, values: (_u, vals) => vals.map((v) => (v == null ? "" : `${+v.toPrecision(3)}`)) }, // a log axis leaves gaps (null)
        ],
        cursor: { y: false, drag: { x: false, y: false } },
      }, [[], [], []], this.plotHost);
    }
    // A log axis takes no zeros or negatives (an objective of 0 s settles at once): floor them.
    const pos = (ys: (number | null)[]) => ys.map((y) => (y === null ? null : Math.max(y, 1e-6)));
    this.plot.setData([data[0], pos(data[1]), pos(data[2])] as uPlot.AlignedData);
  }

  private renderBest(): void {
    const d = this.doc;
    const best = d?.best ?? null;
    this.applyBtn.disabled = !best;
    if (!d) {
      this.bestBox.replaceChildren(h("p", { class: "hint" }, "The best gains so far show here while the tune runs."));
      return;
    }
    if (!best) {
      this.bestBox.replaceChildren(h("p", { class: "hint" }, "no feasible candidate yet"));
      return;
    }
    const start = d.start;
    const rows = Object.entries(best.parameters).map(([path, v]) =>
      h("tr", {}, h("th", {}, path.replace(/^controllers\.\w+\./, "")), h("td", { class: "best-value" }, showValue(v)),
        h("td", { class: "dim" }, start ? showValue(start.parameters[path]) : "–")));
    this.bestBox.replaceChildren(
      h("table", { class: "tune-best-table", id: "tune-best-table" },
        h("thead", {}, h("tr", {}, h("th", {}, ""), h("th", {}, `best (evaluation ${best.position ?? "?"})`), h("th", {}, "start"))),
        h("tbody", {},
          h("tr", { class: "objective" }, h("th", {}, "objective"), h("td", { id: "tune-best-objective" }, fmt(best.objective, 4)),
            h("td", { class: "dim" }, fmt(start?.objective ?? null, 4))),
          ...rows)),
      h("p", { class: "hint set-list", title: "for auvtune run --set" }, best.set.map((s) => `--set ${s}`).join(" ")),
    );
  }

  /**
   * The best gains to the live simulation: optionally a reset (the scenario from its start),
   * the tuned controller if another is live, then set_gains: the server checks them as any
   * gains and answers with the time they took effect.
   */
  private async apply(): Promise<void> {
    const d = this.doc;
    if (!d?.best) return;
    const ctrl = d.controller;
    const { gains, other } = gainsOfParameters(ctrl, d.best.parameters);
    this.applyBtn.disabled = true;
    try {
      const c = ctrl === "adaptive" ? "adaptive" : "pid";
      const before = this.guard?.before(c);
      if (this.guard && !(await this.guard.confirm(c, { ...(before ?? {}), ...(gains as Record<string, number[] | string>) }))) {
        setText(this.applyStatus, "not sent: cancelled");
        return;
      }
      setText(this.applyStatus, "sending…");
      if (this.restart.checked) await this.send("reset", {});
      if (this.liveController() !== ctrl) await this.send("set_controller", { controller: ctrl });
      const ack = await this.send("set_gains", { controller: ctrl, gains });
      this.guard?.applied(c, before && structuredClone(before), `tune ${d.id}'s best`);
      setText(this.applyStatus, `applied to the live ${ctrl} at t = ${(ack.t ?? 0).toFixed(2)} s` + (other.length ? ` (not applied: ${other.join(", ")})` : ""));
    } catch (e) {
      const err = e as CommandError;
      setText(this.applyStatus, `refused${err.field ? ` (${err.field})` : ""}: ${err.message}`);
    } finally {
      this.applyBtn.disabled = false;
    }
  }

  /** For the tests: what the panel shows. */
  view(): { id: string | null; points: number; best: number | null } {
    return { id: this.id, points: this.doc?.convergence?.n.length ?? 0, best: this.doc?.best?.objective ?? null };
  }
}
