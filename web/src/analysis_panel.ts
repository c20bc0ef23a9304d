// The Analysis panel (issue 14): the poles and margins of the live controller at the current
// state (GET /api/analysis), on request and again after every gain change (the `gains` event,
// whoever made it), with a banner when a pole is unstable or a margin is below 6 dB / 30°, the
// pole map and the Bode plot. The server does the analysis off its simulation thread; the page
// asks for one at a time and, when changes come during one, once more after it.

import { api, ApiError } from "./api";
import { ErrorLine, h, setText } from "./dom";
import { analysisQuery, fmtInf, fmtPole, fmtTau, parseAnalysis, verdict, type Analysis, type AnalysisOptions } from "./analysis";
import { BodePlot, drawPoleMap } from "./analysis_plots";

const MAP_HEIGHT_PX = 240;

function select(id: string, label: string, options: [string, string][]): HTMLSelectElement {
  return h("select", { id, "aria-label": label }, ...options.map(([v, text]) => h("option", { value: v }, text)));
}

export class AnalysisPanel {
  readonly root: HTMLElement;
  private readonly controller = select("an-controller", "controller to analyse", [["live", "the live one"], ["pid", "intrinsic PID"], ["adaptive", "adaptive"]]);
  private readonly theta = select("an-theta", "adaptive estimates", [["live", "Θ̂ live (states)"], ["frozen", "Θ̂ frozen"]]);
  private readonly at = select("an-at", "operating point", [["live", "the live state"], ["trim", "level trim at rest"]]);
  private readonly sim = h("input", { type: "checkbox", id: "an-sim" });
  private readonly auto = h("input", { type: "checkbox", id: "an-auto" });
  private readonly run = h("button", { type: "button", class: "primary", id: "an-run" }, "Analyse");
  private readonly status = h("span", { class: "status", id: "an-status", role: "status" });
  private readonly banner = h("div", { class: "an-banner", id: "an-banner", role: "alert", "aria-live": "polite" });
  private readonly errors = new ErrorLine();
  private readonly margins = h("div", { class: "table-wrap", id: "an-margins" });
  private readonly poles = h("div", { class: "table-wrap", id: "an-poles" });
  private readonly map = h("canvas", { class: "an-map", id: "an-map", "aria-label": "pole map: the closed-loop poles in the s-plane" });
  private readonly bodeHost = h("div", { class: "an-bode", id: "an-bode", "aria-label": "Bode plot of the loops broken at the actuators" });
  private readonly bode = new BodePlot(this.bodeHost);
  // The figures and the poles table, hidden until there is something to show.
  private readonly shown = h("div", { class: "hidden", id: "an-results" });
  private result: Analysis | null = null;
  private busy = false;
  private again: string | null = null; // why to analyse once more after the one in flight
  private done = 0; // analyses shown, for the tests
  private mapPoints = 0;

  constructor() {
    this.auto.checked = true;
    this.run.addEventListener("click", () => void this.analyse("on request"));
    for (const el of [this.controller, this.theta, this.at, this.sim]) el.addEventListener("change", () => this.result && void this.analyse("options changed"));
    this.root = h(
      "section", { class: "panel analysis", id: "analysis-panel" },
      h("h2", {}, "Analysis: poles and margins of the closed loop"),
      h("p", { class: "hint" }, "The loop linearised at the operating point by the server (the engine's own sampled step); margins with the loop broken at the actuators, one axis at a time. GM ∞: the phase never crosses −180°; no ωc: |L| never crosses 0 dB."),
      h("div", { class: "row" },
        h("label", { for: "an-controller", class: "lbl" }, "controller"), this.controller,
        h("label", { for: "an-theta", class: "lbl" }, "adaptive"), this.theta,
        h("label", { for: "an-at", class: "lbl" }, "at"), this.at),
      h("div", { class: "actions" }, this.run,
        h("label", { for: "an-auto", title: "analyse again after every gain or plant change, by anyone" }, this.auto, " after every change"),
        h("label", { for: "an-sim", title: "also measure the frequency response on the engine by injection (about 0.5 s more)" }, this.sim, " check on the engine"),
        this.status),
      this.banner, this.errors.el,
      h("h3", {}, "Margins per axis"), this.margins,
      this.shown,
    );
    this.shown.append(
      h("div", { class: "an-figures" },
        h("figure", {}, this.map, h("figcaption", {}, "poles in the s-plane (× per axis: red roll, green pitch, blue yaw, grey others; shaded: unstable)")),
        h("figure", {}, this.bodeHost, h("figcaption", {}, "Bode of L per axis; | gain crossover, ¦ phase crossover; dashed: 0 dB, −180°"))),
      h("h3", {}, "Poles, slowest first"), this.poles,
    );
    this.renderEmpty();
  }

  private options(): AnalysisOptions {
    return {
      controller: this.controller.value as AnalysisOptions["controller"], theta: this.theta.value as AnalysisOptions["theta"],
      at: this.at.value as AnalysisOptions["at"], sim: this.sim.checked,
    };
  }

  /**
   * Something the analysis depends on changed (gains, plant, controller, reset; `why` says which
   * and by whom): analyse again if the user has analysed once and keeps "after every change".
   */
  changed(why: string): void {
    if (this.result && this.auto.checked) void this.analyse(why);
  }

  private async analyse(why: string): Promise<void> {
    if (this.busy) {
      this.again = why;
      return;
    }
    this.busy = true;
    this.run.disabled = true;
    setText(this.status, `analysing (${why})…`);
    const t0 = performance.now();
    try {
      const a = parseAnalysis(await api("GET", analysisQuery(this.options())));
      this.errors.clear();
      this.result = a;
      this.done++;
      this.render(a);
      const where = a.kind === "trim" ? "a level trim" : `the live state at t = ${fmtInf(a.live_t_s, 5)} s`;
      setText(this.status, `${a.controller} at ${where} · ${why} · ${Math.round(performance.now() - t0)} ms`);
    } catch (e) {
      const msg = e instanceof ApiError
        ? e.status === 503 ? `the server is busy: ${e.message}` : `refused${e.field ? ` (${e.field})` : ""}: ${e.message}`
        : `the answer could not be read: ${(e as Error).message}`;
      this.errors.show(msg);
      setText(this.status, "not analysed");
    } finally {
      this.busy = false;
      this.run.disabled = false;
      if (this.again !== null) {
        const next = this.again;
        this.again = null;
        void this.analyse(next);
      }
    }
  }

  private renderEmpty(): void {
    this.banner.className = "an-banner";
    this.margins.replaceChildren(h("p", { class: "hint" }, "Analyse to see the margins, the pole map and the Bode plot."));
    this.poles.replaceChildren();
  }

  private render(a: Analysis): void {
    const v = verdict(a);
    this.banner.className = `an-banner shown ${v.level}`;
    this.banner.replaceChildren(
      h("strong", {}, v.level === "bad" ? "Unstable: " : v.level === "warn" ? "Warning: " : "Stable, margins above 6 dB / 30°"),
      ...v.messages.flatMap((m, i) => [i ? " · " : "", m]));
    const rows = a.loops.map((l) => h("tr", { "data-axis": l.axis },
      h("td", {}, h("span", { class: `an-dot an-${l.axis}` }), ` ${l.axis}${l.saturated ? " (clipped)" : ""}`),
      h("td", { class: l.gain_margin_db !== null && l.gain_margin_db < 6 ? "low" : "" }, fmtInf(l.gain_margin_db, 3, "dB")),
      h("td", { class: l.phase_margin_deg !== null && l.phase_margin_deg < 30 ? "low" : "" }, fmtInf(l.phase_margin_deg, 3, "°", "no ωc")),
      h("td", {}, fmtInf(l.crossover_w_radps, 3, "", "–")),
      h("td", {}, l.delay_margin_s === null ? "no ωc" : fmtInf(l.delay_margin_s * 1000, 3, "ms")),
      h("td", {}, fmtInf(l.disk_alpha, 3)),
      h("td", {}, `±${fmtInf(l.disk_gain_margin_db, 3, "dB")}`),
      h("td", {}, `±${fmtInf(l.disk_phase_margin_deg, 3, "°")}`)));
    this.margins.replaceChildren(h("table", { class: "grid an-table", id: "an-margins-table" },
      h("thead", {}, h("tr", {}, ...["axis", "GM", "PM", "ωc [rad/s]", "delay margin", "disk α", "disk GM", "disk PM"].map((t) => h("th", {}, t)))),
      h("tbody", {}, ...rows)));
    const poleRows = a.poles.map((p) => h("tr", { class: p.z_abs > 1 + 1e-9 ? "unstable" : "" },
      h("td", {}, fmtPole(p)), h("td", {}, fmtInf(p.wn_radps, 4)), h("td", {}, fmtInf(p.zeta, 3)), h("td", {}, fmtTau(p)),
      h("td", { class: "an-dominant" }, `${p.dominant} (${p.group}, ${Math.round(100 * p.participation)} %)`)));
    this.poles.replaceChildren(h("table", { class: "grid an-table", id: "an-poles-table" },
      h("thead", {}, h("tr", {}, ...["s [1/s]", "ωn [rad/s]", "ζ", "τ"].map((t) => h("th", {}, t)), h("th", { class: "an-dominant" }, "dominant state (group, share)"))),
      h("tbody", {}, ...poleRows)));
    if (a.simulated.length) {
      const agree = a.simulated.filter((p) => p.agrees).length;
      this.margins.append(h("p", { class: "hint", id: "an-sim-line" }, `on the engine: ${agree} of ${a.simulated.length} frequencies agree with the linear response within 1 dB and 5°`));
    }
    if (a.notes.length) this.margins.append(h("p", { class: "hint" }, a.notes.join("; ")));
    this.shown.classList.remove("hidden"); // before drawing: the figures take their widths from the page
    this.mapPoints = drawPoleMap(this.map, a.poles, Math.max(280, this.map.clientWidth || 420), MAP_HEIGHT_PX);
    this.bode.set(a);
  }

  /** For the tests: what the panel shows. */
  view(): { done: number; busy: boolean; level: string | null; poles: number; mapPoints: number; gains: Record<string, unknown> | null } {
    return {
      done: this.done, busy: this.busy, level: this.result ? verdict(this.result).level : null,
      poles: this.result?.poles.length ?? 0, mapPoints: this.mapPoints, gains: this.result?.gains ?? null,
    };
  }
}
