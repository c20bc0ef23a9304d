// The time-series plots (uPlot), in the terms of the paper's figures: attitude against its
// setpoints (Fig. 5), body and NED angular velocities (Fig. 6), control moments with the
// torque limits (Fig. 7), the geodesic error, and Θ̂ against the nominal values.
//
// Live, every plot shows the last `windowS` seconds of simulation time up to the newest
// sample (so late or bunched batches never make the picture jump). Frozen, they show a copy
// of that window while the simulation runs on; dragging zooms (and freezes), double-click
// zooms back out. All plots share the x range and the cursor. Redrawn at most once per
// animation frame, and only when something changed.
//
// The plant's parts (shared/PLANT.md) add series while they are on: the measured attitude and
// rates (sensors) as thin dotted lines over the true ones, the achieved torque (thrusters) and
// the disturbance torque beside the control moments, and a plot of the thrust per thruster with
// its limits, shown only with the thruster model. A plant change rebuilds the plots it affects.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { h, setText } from "./dom";
import { decimate, resample, valueAtTime, type PlotData } from "./decimate";
import { axisWidthPx, tickLabels } from "./format";
import type { ColumnRing } from "./ring";
import { thrustColumn, type Column, type KeptRun, type Telemetry } from "./telemetry";
import type { Config } from "./protocol";
import { plantShape, THRUSTER_COLORS, thrustLimits } from "./plant";

export interface SeriesDef {
  label: string;
  col: Column;
  color: string;
  dash?: number[];
  width?: number;
  alpha?: number; // the stroke's opacity (measured series are drawn lighter)
  overlay?: boolean; // kept runs of this column are drawn too
}

interface Guide {
  y: number;
  color: string;
  label?: string;
}

export interface PlotDef {
  key: string;
  title: string;
  unit: string;
  digits: number;
  series: SeriesDef[];
  /** Series that depend on the plant (drawn after `series`). */
  extra?: (cfg: Config | null) => SeriesDef[];
  /** Whether the plot means anything with this config (else it is hidden). */
  available?: (cfg: Config | null) => boolean;
  guides?: (cfg: Config | null) => Guide[];
  yRange?: (min: number, max: number, cfg: Config | null) => [number, number];
  /** The y range takes the guides in too (Θ̂ against its nominal values). */
  fitGuides?: boolean;
  note?: string;
}

/** The measured attitude or rates (sensors on), drawn thin and dotted over the true ones. */
const measured = (defs: [string, Column, string][]) => (cfg: Config | null): SeriesDef[] =>
  plantShape(cfg?.plant).sensors ? defs.map(([label, col, color]) => ({ label, col, color, dash: [2, 2], width: 1, alpha: 0.75 })) : [];

const RED = "#d1495b";
const GREEN = "#2e8b57";
const BLUE = "#3b6fd8";
const THETA_COLORS = ["#d1495b", "#e8a33d", "#2e8b57", "#1f9aa6", "#3b6fd8", "#8e5cc9"];
// Θ = (Ixx, a_p, Iyy, a_q, Izz, a_r): inertias in kg m² and quadratic damping in N m s², drawn
// in two plots (one unit per axis) with Θ's indices kept, so theta_hat_k is the same column.
const INERTIA_IDX = [0, 2, 4];
const DAMPING_IDX = [1, 3, 5];
const THETA_LABELS = ["Îxx", "âp", "Îyy", "âq", "Îzz", "âr"];
const thetaNominal = (cfg: Config | null, k: number): number => {
  if (!cfg) return NaN;
  const axis = k >> 1;
  return k % 2 === 0 ? cfg.vehicle.inertia[axis] : cfg.vehicle.damping_quadratic[axis];
};
const thetaPlot = (key: string, title: string, unit: string, idx: number[]): PlotDef => ({
  key, title, unit, digits: 4,
  note: "adaptive controller only",
  series: idx.map((k) => ({ label: THETA_LABELS[k], col: `theta_hat_${k}` as Column, color: THETA_COLORS[k] })),
  guides: (cfg) => (cfg ? idx.map((k) => ({ y: thetaNominal(cfg, k), color: THETA_COLORS[k] })) : []),
  fitGuides: true,
});

export const PLOT_DEFS: PlotDef[] = [
  {
    key: "attitude", title: "Attitude and setpoints (Fig. 5)", unit: "deg", digits: 2,
    series: [
      { label: "φ", col: "phi", color: RED, overlay: true },
      { label: "θ", col: "theta", color: GREEN, overlay: true },
      { label: "ψ", col: "psi", color: BLUE, overlay: true },
      { label: "φd", col: "phi_d", color: RED, dash: [6, 4] },
      { label: "θd", col: "theta_d", color: GREEN, dash: [6, 4] },
      { label: "ψd", col: "psi_d", color: BLUE, dash: [6, 4] },
    ],
    extra: measured([["φm", "phi_m", RED], ["θm", "theta_m", GREEN], ["ψm", "psi_m", BLUE]]),
  },
  {
    key: "error", title: "Geodesic attitude error 2 acos|w̃|", unit: "deg", digits: 3,
    series: [{ label: "error", col: "err_deg", color: "#7a7f87", overlay: true }], // a grey that reads on both themes
    yRange: (min, max) => [Math.min(0, min), Math.max(max * 1.05, 0.5)],
  },
  {
    key: "torque", title: "Control moments τ (Fig. 7)", unit: "N m", digits: 2,
    series: [
      { label: "τx", col: "tau_x", color: RED, overlay: true },
      { label: "τy", col: "tau_y", color: GREEN, overlay: true },
      { label: "τz", col: "tau_z", color: BLUE, overlay: true },
    ],
    extra: (cfg) => {
      const shape = plantShape(cfg?.plant);
      const out: SeriesDef[] = [];
      if (shape.thrusters) {
        out.push(
          { label: "τach x", col: "tau_ach_x", color: RED, dash: [8, 3], width: 1.5, alpha: 0.7 },
          { label: "τach y", col: "tau_ach_y", color: GREEN, dash: [8, 3], width: 1.5, alpha: 0.7 },
          { label: "τach z", col: "tau_ach_z", color: BLUE, dash: [8, 3], width: 1.5, alpha: 0.7 },
        );
      }
      if (shape.disturbance) {
        out.push(
          { label: "τdist x", col: "tau_dist_x", color: "#a0522d", dash: [2, 2] },
          { label: "τdist y", col: "tau_dist_y", color: "#708090", dash: [2, 2] },
          { label: "τdist z", col: "tau_dist_z", color: "#9acd32", dash: [2, 2] },
        );
      }
      return out;
    },
    guides: (cfg) => {
      const lim = cfg?.controllers.torque_limit ?? 50;
      const out = [
        { y: lim, color: "#b00020", label: `+${lim} N m limit` },
        { y: -lim, color: "#b00020", label: `−${lim} N m limit` },
      ];
      // The plant's torque box clips again, at its own limit.
      const box = cfg?.plant?.actuators;
      if (box && box.model === "torque_box" && box.torque_limit_Nm !== lim) {
        const b = box.torque_limit_Nm;
        out.push({ y: b, color: "#e07000", label: `+${b} N m box` }, { y: -b, color: "#e07000", label: `−${b} N m box` });
      }
      return out;
    },
    yRange: (min, max, cfg) => {
      const lim = (cfg?.controllers.torque_limit ?? 50) * 1.12;
      return [Math.min(min, -lim), Math.max(max, lim)];
    },
  },
  {
    key: "thrust", title: "Thrust per thruster f_i with its limits", unit: "N", digits: 2,
    note: "thruster model only",
    series: [],
    extra: (cfg) => {
      const th = cfg?.plant?.actuators.thrusters ?? [];
      return plantShape(cfg?.plant).thrusters ? th.map((_, i) => ({ label: `f${i + 1}`, col: thrustColumn(i), color: THRUSTER_COLORS[i % THRUSTER_COLORS.length] })) : [];
    },
    available: (cfg) => plantShape(cfg?.plant).thrusters > 0,
    guides: (cfg) => {
      if (!plantShape(cfg?.plant).thrusters) return [];
      const lims = thrustLimits(cfg!.plant!.actuators.thrusters);
      const n = cfg!.plant!.actuators.thrusters.length;
      return lims.map((g) => ({
        y: g.y, color: g.kind === "max" ? "#b00020" : "#5a3fb0",
        label: `${g.kind} ${g.y} N${g.which.length === n ? "" : ` (f${g.which.join(", f")})`}`,
      }));
    },
    yRange: (min, max, cfg) => {
      const lims = thrustLimits(cfg?.plant?.actuators.thrusters ?? []).map((g) => g.y);
      if (!lims.length) return [min, max];
      const lo = Math.min(...lims);
      const hi = Math.max(...lims);
      const pad = (hi - lo) * 0.08;
      return [Math.min(min, lo - pad), Math.max(max, hi + pad)];
    },
  },
  {
    key: "rates", title: "Body angular velocity ω_B (Fig. 6)", unit: "rad/s", digits: 4,
    series: [
      { label: "p", col: "p", color: RED, overlay: true },
      { label: "q", col: "q", color: GREEN, overlay: true },
      { label: "r", col: "r", color: BLUE, overlay: true },
    ],
    extra: measured([["pm", "p_m", RED], ["qm", "q_m", GREEN], ["rm", "r_m", BLUE]]),
  },
  {
    key: "rates_ned", title: "NED angular velocity ω_N = R ω_B (Fig. 6)", unit: "rad/s", digits: 4,
    series: [
      { label: "ωN", col: "omega_n_x", color: RED },
      { label: "ωE", col: "omega_n_y", color: GREEN },
      { label: "ωD", col: "omega_n_z", color: BLUE },
    ],
  },
  thetaPlot("theta_hat", "Adaptive estimates Θ̂: inertias Î against nominal (dashed)", "kg m²", INERTIA_IDX),
  thetaPlot("theta_hat_a", "Adaptive estimates Θ̂: damping â against nominal (dashed)", "N m s²", DAMPING_IDX),
];

/** The plots' axis, grid and background colours: the theme's CSS variables (style.css). */
export function plotColors(): { axis: string; grid: string; tick: string; bg: string; ink: string } {
  const cs = getComputedStyle(document.documentElement);
  const v = (name: string, dflt: string) => cs.getPropertyValue(name).trim() || dflt;
  return { axis: v("--plot-axis", "#555"), grid: v("--plot-grid", "#e6e6e6"), tick: v("--plot-tick", "#ccc"), bg: v("--panel", "#fff"), ink: v("--ink", "#1d2330") };
}

// The limit lines' dark reds and purples vanish on the dark theme's background: lighter twins.
const DARK_GUIDES: Record<string, string> = { "#b00020": "#ff6b81", "#e07000": "#ffa040", "#5a3fb0": "#a58bff" };
const guideColor = (c: string): string => (document.documentElement.dataset.theme === "dark" ? DARK_GUIDES[c] ?? c : c);

function withAlpha(hex: string, a: number): string {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${(n >> 16) & 255}, ${(n >> 8) & 255}, ${n & 255}, ${a})`;
}

const OVERLAY_DASH = [[2, 3], [8, 3, 2, 3], [1, 2], [10, 4]];

class Plot {
  readonly root: HTMLElement;
  readonly readout: HTMLElement;
  readonly legend: HTMLElement;
  readonly chartHost: HTMLElement;
  u: uPlot | null = null;
  visible = true; // switched on by the user
  available = true; // means something with the config (the thrust plot: thrusters on)
  onScreen = true; // inside the viewport (plots scrolled away are not drawn)
  stale = false; // data changed while it was not drawn
  hidden = new Set<string>(); // labels of the series the user switched off
  series: SeriesDef[] = []; // def.series and the plant's extra ones, as built
  private overlays: { run: KeptRun; def: SeriesDef }[] = [];
  private cols: number[] = [];
  private buf: PlotData = { x: [], ys: [] };
  private overlayBufs: (number | null)[][] = [];
  private readoutAt = 0;
  private seriesOpts: uPlot.Series[] = []; // as given to uPlot (which turns stroke into a function)

  constructor(readonly def: PlotDef, private readonly board: PlotBoard) {
    this.readout = h("span", { class: "readout" });
    const png = h("button", { type: "button", class: "icon png", title: "save this plot as a PNG (what is on screen, with its title and legend)", "aria-label": `save ${def.key} as PNG`, "data-png": def.key }, "PNG");
    png.addEventListener("click", () => this.exportPng());
    this.legend = h("div", { class: "legend" });
    this.chartHost = h("div", { class: "chart" });
    this.root = h(
      "section",
      { class: "plot", "data-plot": def.key },
      h("div", { class: "plot-head" }, h("h3", {}, def.title, h("span", { class: "unit" }, ` [${def.unit}]`), def.note ? h("span", { class: "note" }, ` ${def.note}`) : null), png, this.readout),
      this.chartHost,
      this.legend,
    );
  }

  build(width: number, height: number, runs: KeptRun[]): void {
    this.u?.destroy();
    const d = this.def;
    this.overlays = [];
    for (const run of runs) for (const s of d.series) if (s.overlay) this.overlays.push({ run, def: s });
    this.series = [...d.series, ...(d.extra?.(this.board.config()) ?? [])];
    this.cols = this.series.map((s) => this.board.tm.col(s.col));
    const series: uPlot.Series[] = [{ label: "t" }];
    this.series.forEach((s) => {
      const stroke = s.alpha !== undefined ? withAlpha(s.color, s.alpha) : s.color;
      series.push({ label: s.label, stroke, width: s.width ?? 1, dash: s.dash, show: !this.hidden.has(s.label), points: { show: false } });
    });
    this.overlays.forEach((o) => {
      const runIndex = runs.indexOf(o.run);
      const label = `${o.def.label} #${o.run.id}`;
      series.push({
        label, stroke: withAlpha(o.def.color, 0.55), width: 1.25,
        dash: OVERLAY_DASH[runIndex % OVERLAY_DASH.length], points: { show: false },
        show: !this.hidden.has(label),
      });
    });
    const board = this.board;
    const colors = plotColors();
    const opts: uPlot.Options = {
      width, height,
      legend: { show: false },
      series,
      scales: {
        x: { time: false, range: () => [board.xMin, board.xMax] },
        y: {
          range: (_u, min, max) => {
            if (!Number.isFinite(min) || !Number.isFinite(max)) {
              // No samples (Θ̂ while the PID runs): fit the guides, if any.
              const ys = (d.guides?.(board.config()) ?? []).map((g) => g.y);
              return ys.length ? [Math.min(0, ...ys) * 1.2, Math.max(...ys) * 1.25] : [-1, 1];
            }
            let [lo, hi] = d.yRange ? d.yRange(min, max, board.config()) : [min, max];
            if (d.fitGuides) {
              for (const g of d.guides?.(board.config()) ?? []) {
                lo = Math.min(lo, g.y);
                hi = Math.max(hi, g.y);
              }
            }
            if (hi - lo < 1e-6) {
              const m = Math.max(Math.abs(hi) * 0.1, 0.5);
              return [lo - m, hi + m];
            }
            const pad = (hi - lo) * 0.06;
            return [lo - pad, hi + pad];
          },
        },
      },
      axes: [
        {
          stroke: colors.axis, grid: { stroke: colors.grid }, ticks: { stroke: colors.tick }, size: 26,
          label: "t [s]", labelSize: 16, labelFont: "11px system-ui, sans-serif", font: "11px system-ui, sans-serif",
          values: (_u, vals) => tickLabels(vals),
        },
        {
          stroke: colors.axis, grid: { stroke: colors.grid }, ticks: { stroke: colors.tick }, font: "11px system-ui, sans-serif",
          // As wide as the longest label needs (a fixed 52 px cut "0.00005" to "00005").
          size: (_u, values) => axisWidthPx(values),
          values: (_u, vals) => tickLabels(vals),
        },
      ],
      cursor: {
        sync: { key: "auvtune" },
        y: false, // a horizontal hair means nothing in the other, synced plots
        drag: { x: true, y: false, setScale: false },
        points: { show: false },
        bind: { dblclick: () => () => null },
      },
      hooks: {
        setSelect: [
          (u) => {
            if (u.select.width > 4) {
              const a = u.posToVal(u.select.left, "x");
              const b = u.posToVal(u.select.left + u.select.width, "x");
              board.zoom(a, b);
            }
            if (u.select.width > 0) u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);
          },
        ],
        setCursor: [() => this.updateReadout(true)],
        draw: [(u) => this.drawGuides(u)],
      },
    };
    this.seriesOpts = series;
    this.u = new uPlot(opts, [[]], this.chartHost);
    this.u.over.addEventListener("dblclick", () => board.zoomOut());
    this.u.over.title = "drag to zoom (freezes the plots), double-click to zoom out";
    this.buildLegend(series);
  }

  private buildLegend(series: uPlot.Series[]): void {
    this.legend.replaceChildren();
    series.forEach((s, i) => {
      if (i === 0) return;
      const sw = h("span", { class: "swatch" });
      sw.style.borderTopColor = String(s.stroke);
      if (s.dash) sw.classList.add(s.dash[0] <= 2 ? "dotted" : "dashed");
      const label = String(s.label);
      const chip = h("button", { type: "button", class: "chip", title: "show or hide", "data-series": label }, sw, label);
      chip.classList.toggle("off", this.hidden.has(label));
      chip.addEventListener("click", () => {
        const show = this.hidden.has(label);
        if (show) this.hidden.delete(label);
        else this.hidden.add(label);
        chip.classList.toggle("off", !show);
        this.u?.setSeries(i, { show });
      });
      this.legend.append(chip);
    });
  }

  private drawGuides(u: uPlot): void {
    const guides = this.def.guides?.(this.board.config());
    if (!guides?.length) return;
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    ctx.save();
    ctx.lineWidth = Math.max(1, devicePixelRatio);
    ctx.setLineDash([6 * devicePixelRatio, 4 * devicePixelRatio]);
    ctx.font = `${11 * devicePixelRatio}px sans-serif`;
    for (const g of guides) {
      const y = Math.round(u.valToPos(g.y, "y", true)) + 0.5;
      if (y < top || y > top + height) continue;
      ctx.strokeStyle = guideColor(g.color);
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
      if (g.label) {
        ctx.fillStyle = guideColor(g.color);
        ctx.textAlign = "right";
        ctx.textBaseline = g.y >= 0 ? "bottom" : "top";
        ctx.fillText(g.label, left + width - 4 * devicePixelRatio, g.y >= 0 ? y - 2 * devicePixelRatio : y + 2 * devicePixelRatio);
      }
    }
    ctx.restore();
  }

  /** New data for the range [board.xMin, board.xMax] of `ring`. */
  render(ring: ColumnRing, i0: number, i1: number, offset: number): void {
    const u = this.u;
    if (!u || !this.visible || !this.available) return;
    if (!this.onScreen) {
      this.stale = true;
      return;
    }
    this.stale = false;
    // One bucket per two CSS pixels: each keeps two points, so about one point per pixel.
    const buckets = Math.max(50, Math.floor((u.bbox.width / devicePixelRatio || u.width) / 2));
    decimate(ring, i0, i1, buckets, this.cols, this.buf);
    const data: (number | null)[][] = [this.buf.x, ...this.buf.ys];
    this.overlays.forEach((o, k) => {
      const y = o.run.cols.get(o.def.col);
      this.overlayBufs[k] = resample({ t: o.run.t, y: y ?? new Float32Array(0) }, this.buf.x, offset, this.overlayBufs[k]);
      data.push(this.overlayBufs[k]);
    });
    u.setData(data as uPlot.AlignedData);
    this.updateReadout(false);
  }

  /** Raw values at the cursor, or the newest ones when the cursor is off the plot. */
  updateReadout(fromCursor: boolean): void {
    const u = this.u;
    if (!u) return;
    const now = performance.now();
    const left = u.cursor.left ?? -1;
    if (!fromCursor && left < 0 && now - this.readoutAt < 100) return;
    this.readoutAt = now;
    const { ring } = this.board.source();
    if (!ring.length) return setText(this.readout, "no samples yet");
    const t = left >= 0 ? u.posToVal(left, "x") : ring.lastT;
    const i = ring.nearest(t);
    if (i < 0) return;
    const ti = ring.tAt(i);
    // Non-breaking spaces inside an item, plain ones between: a narrow plot wraps the readout
    // between items onto its second line rather than cutting the last ones off (ψd at 1280 px).
    const parts = [`${left >= 0 ? "cursor" : "latest"}\u00a0t\u00a0=\u00a0${ti.toFixed(3)}\u00a0s`];
    this.series.forEach((s, k) => {
      const v = ring.valueAt(this.cols[k], i);
      parts.push(`${s.label}\u00a0${Number.isNaN(v) ? "–" : v.toFixed(this.def.digits)}`);
    });
    // Overlaid runs at the same plot time, aligned as drawn (run time = t - offset).
    const { offset } = this.board.source();
    for (const o of this.overlays) {
      const y = o.run.cols.get(o.def.col);
      const v = y ? valueAtTime({ t: o.run.t, y }, ti - offset) : null;
      if (v !== null) parts.push(`${o.def.label}#${o.run.id}\u00a0${v.toFixed(this.def.digits)}`);
    }
    setText(this.readout, parts.join("  "));
  }

  setSize(width: number, height: number): void {
    this.u?.setSize({ width, height });
  }

  /**
   * The plot as a PNG: its title and unit, uPlot's canvas as drawn (axes, guides, series) and a
   * legend of the series shown, on the theme's background (the canvas itself is transparent).
   */
  async exportPng(): Promise<void> {
    const u = this.u;
    if (!u) return;
    const src = u.ctx.canvas;
    const k = src.width / Math.max(1, u.width); // device pixels per CSS pixel
    const c = plotColors();
    // Colours and dashes as configured, shown or hidden as now.
    const shown = this.seriesOpts.map((s, i) => ({ s, i })).filter(({ i }) => i > 0 && u.series[i]?.show !== false);
    const head = Math.round(22 * k);
    const legend = Math.round(20 * k);
    const out = document.createElement("canvas");
    out.width = src.width;
    out.height = src.height + head + legend;
    const ctx = out.getContext("2d")!;
    ctx.fillStyle = c.bg;
    ctx.fillRect(0, 0, out.width, out.height);
    ctx.fillStyle = c.ink;
    ctx.font = `600 ${Math.round(13 * k)}px system-ui, sans-serif`;
    ctx.textBaseline = "middle";
    const { xMin, xMax } = this.board;
    ctx.fillText(`${this.def.title} [${this.def.unit}]   t ${xMin.toFixed(2)} – ${xMax.toFixed(2)} s`, 8 * k, head / 2);
    ctx.drawImage(src, 0, head);
    ctx.font = `${Math.round(11 * k)}px system-ui, sans-serif`;
    let x = 52 * k;
    const y = head + src.height + legend / 2;
    for (const { s } of shown) {
      const label = String(s.label);
      ctx.strokeStyle = String(s.stroke);
      ctx.lineWidth = 2 * k;
      ctx.setLineDash((s.dash ?? []).map((d) => d * k));
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + 16 * k, y);
      ctx.stroke();
      ctx.fillStyle = c.ink;
      ctx.fillText(label, x + 20 * k, y);
      x += 28 * k + ctx.measureText(label).width;
    }
    const blob = await new Promise<Blob | null>((r) => out.toBlob(r, "image/png"));
    if (!blob) return;
    const a = h("a", { href: URL.createObjectURL(blob), download: `auvtune-${this.def.key}-${xMin.toFixed(2)}-${xMax.toFixed(2)}.png` });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
  }
}

export class PlotBoard {
  readonly plots: Plot[];
  windowS = 30;
  xMin = 0;
  xMax = 30;
  frozen: { ring: ColumnRing; offset: number; min: number; max: number } | null = null;
  private zoomRange: [number, number] | null = null;
  private lastVersion = -1;
  private drawnT = NaN; // newest sample time in the last live redraw
  private urgent = false;

  /** The next samples matter at once (a new setpoint): draw them without waiting for a pixel. */
  hurry(): void {
    this.urgent = true;
  }
  private dirty = true;
  private overlayRuns: KeptRun[] = [];
  private readonly plotHeight = 164; // 150 px of plot as before, and the x axis' "t [s]"
  onFreezeChange: (frozen: boolean) => void = () => {};
  renders = 0;
  lastRenderMs = 0;

  constructor(readonly host: HTMLElement, readonly tm: Telemetry, readonly config: () => Config | null) {
    this.plots = PLOT_DEFS.map((d) => new Plot(d, this));
    for (const p of this.plots) host.append(p.root);
    const ro = new ResizeObserver(() => this.resize());
    ro.observe(host);
    // Only plots in the viewport are drawn; one scrolled into view is drawn at once.
    const io = new IntersectionObserver((entries) => {
      for (const e of entries) {
        const p = this.plots.find((x) => x.root === e.target);
        if (!p) continue;
        p.onScreen = e.isIntersecting;
        if (p.onScreen && p.stale) this.dirty = true;
      }
    });
    for (const p of this.plots) io.observe(p.root);
    this.rebuild();
  }

  private width(): number {
    return Math.max(300, this.host.clientWidth - 2);
  }

  rebuild(): void {
    this.shapeKey = this.shapeOf();
    for (const p of this.plots) {
      p.available = p.def.available?.(this.config()) ?? true;
      p.root.classList.toggle("hidden", !(p.visible && p.available));
      p.build(this.width(), this.plotHeight, this.overlayRuns);
    }
    this.dirty = true;
    this.onAvailability();
  }

  private shapeKey = "";
  /** Called after a rebuild: which plots mean something may have changed (the toolbar's toggles). */
  onAvailability: () => void = () => {};

  /** What the plots' series depend on in the config: the plant's parts and the layout's size and limits. */
  private shapeOf(): string {
    const cfg = this.config();
    const th = cfg?.plant?.actuators.thrusters ?? [];
    return `${plantShape(cfg?.plant).key}|${th.map((t) => `${t.min_N},${t.max_N}`).join(";")}|${cfg?.plant?.actuators.torque_limit_Nm}`;
  }

  /** The config changed (hello, a plant change, a reset): rebuild the plots if their series did. */
  configChanged(): void {
    if (this.shapeOf() !== this.shapeKey) this.rebuild();
    else this.dirty = true;
  }

  private resize(): void {
    for (const p of this.plots) p.setSize(this.width(), this.plotHeight);
    this.dirty = true;
  }

  setOverlays(runs: KeptRun[]): void {
    this.overlayRuns = runs;
    this.rebuild();
  }

  setVisible(key: string, on: boolean): void {
    const p = this.plots.find((x) => x.def.key === key);
    if (!p) return;
    p.visible = on;
    p.root.classList.toggle("hidden", !(on && p.available));
    this.dirty = true;
  }

  setWindow(s: number): void {
    this.windowS = s;
    if (this.frozen) this.resume();
    this.dirty = true;
  }

  /** The samples the plots show now: the live ring, or the frozen copy. */
  source(): { ring: ColumnRing; offset: number } {
    return this.frozen ?? { ring: this.tm.ring, offset: this.tm.current.t0 };
  }

  /** Holds what is on screen now: a copy of the samples in the displayed range. */
  freeze(): void {
    if (this.frozen) return;
    const ring = this.tm.ring;
    const [min, max] = [this.xMin, this.xMax];
    const copy = ring.copyRange(Math.max(0, ring.lowerBound(min) - 1), Math.min(ring.length, ring.lowerBound(max + 1e-9) + 1));
    this.frozen = { ring: copy, offset: this.tm.current.t0, min, max };
    this.zoomRange = null;
    this.dirty = true;
    this.onFreezeChange(true);
  }

  resume(): void {
    this.frozen = null;
    this.zoomRange = null;
    this.dirty = true;
    this.onFreezeChange(false);
  }

  zoom(a: number, b: number): void {
    if (!(b > a)) return;
    this.freeze();
    this.zoomRange = [a, b];
    this.dirty = true;
  }

  zoomOut(): void {
    if (!this.frozen) return;
    this.zoomRange = null;
    this.dirty = true;
  }

  invalidate(): void {
    this.dirty = true;
  }

  /** The visible time range, for the CSV export. */
  visible(): { ring: ColumnRing; i0: number; i1: number } {
    const { ring } = this.source();
    return { ring, i0: ring.lowerBound(this.xMin), i1: ring.lowerBound(this.xMax + 1e-9) };
  }

  /** Called once per animation frame; returns whether it drew. */
  render(): boolean {
    // Live, redraw once the newest sample has moved the picture by a pixel: a rolling 30 s
    // window on 1100 px moves a pixel every 27 ms of simulation time; redrawing more often
    // draws the same picture.
    const ring0 = this.tm.ring;
    const pxS = this.windowS / Math.max(100, this.width() - 60);
    const moved = ring0.length > 0 && !(Math.abs(ring0.lastT - this.drawnT) < pxS);
    const liveChanged = !this.frozen && this.tm.version !== this.lastVersion && (moved || this.urgent);
    if (!liveChanged && !this.dirty) return false;
    this.urgent = false;
    this.drawnT = ring0.length ? ring0.lastT : NaN;
    const t0 = performance.now();
    this.lastVersion = this.tm.version;
    this.dirty = false;
    const { ring, offset } = this.source();
    if (this.frozen) {
      [this.xMin, this.xMax] = this.zoomRange ?? [this.frozen.min, this.frozen.max];
    } else if (ring.length && ring.lastT > this.windowS) {
      this.xMax = ring.lastT;
      this.xMin = this.xMax - this.windowS;
    } else {
      [this.xMin, this.xMax] = [0, this.windowS];
    }
    // One sample either side, so lines run to the edges.
    const i0 = Math.max(0, ring.lowerBound(this.xMin) - 1);
    const i1 = Math.min(ring.length, ring.lowerBound(this.xMax + 1e-9) + 1);
    for (const p of this.plots) p.render(ring, i0, i1, offset);
    this.renders++;
    this.lastRenderMs = performance.now() - t0;
    return true;
  }
}
