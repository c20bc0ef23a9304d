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
import { decimate, resample, type PlotData } from "./decimate";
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
  note?: string;
}

/** The measured attitude or rates (sensors on), drawn thin and dotted over the true ones. */
const measured = (defs: [string, Column, string][]) => (cfg: Config | null): SeriesDef[] =>
  plantShape(cfg?.plant).sensors ? defs.map(([label, col, color]) => ({ label, col, color, dash: [2, 2], width: 1, alpha: 0.75 })) : [];

const RED = "#d1495b";
const GREEN = "#2e8b57";
const BLUE = "#3b6fd8";
const THETA_COLORS = ["#d1495b", "#e8a33d", "#2e8b57", "#1f9aa6", "#3b6fd8", "#8e5cc9"];
const THETA_LABELS = ["Îxx", "âp", "Îyy", "âq", "Îzz", "âr"];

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
    series: [{ label: "error", col: "err_deg", color: "#444", overlay: true }],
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
  {
    key: "theta_hat", title: "Adaptive estimates Θ̂ against nominal (dashed)", unit: "kg m², N m s²", digits: 4,
    note: "adaptive controller only",
    series: THETA_LABELS.map((label, i) => ({ label, col: `theta_hat_${i}` as Column, color: THETA_COLORS[i] })),
    guides: (cfg) => {
      if (!cfg) return [];
      const I = cfg.vehicle.inertia;
      const a = cfg.vehicle.damping_quadratic;
      const nominal = [I[0], a[0], I[1], a[1], I[2], a[2]];
      return nominal.map((y, i) => ({ y, color: THETA_COLORS[i] }));
    },
  },
];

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

  constructor(readonly def: PlotDef, private readonly board: PlotBoard) {
    this.readout = h("span", { class: "readout" });
    this.legend = h("div", { class: "legend" });
    this.chartHost = h("div", { class: "chart" });
    this.root = h(
      "section",
      { class: "plot", "data-plot": def.key },
      h("div", { class: "plot-head" }, h("h3", {}, def.title, h("span", { class: "unit" }, ` [${def.unit}]`), def.note ? h("span", { class: "note" }, ` ${def.note}`) : null), this.readout),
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
            for (const g of d.guides?.(board.config()) ?? []) {
              if (d.key === "theta_hat") {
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
        { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 28, values: (_u, vals) => vals.map((v) => `${+v.toFixed(2)}`) },
        { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 52, values: (_u, vals) => vals.map((v) => `${+v.toPrecision(4)}`) },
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
      ctx.strokeStyle = g.color;
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
      if (g.label) {
        ctx.fillStyle = g.color;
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
    const parts = [`${left >= 0 ? "cursor" : "latest"} t = ${ring.tAt(i).toFixed(3)} s`];
    this.series.forEach((s, k) => {
      const v = ring.valueAt(this.cols[k], i);
      parts.push(`${s.label} ${Number.isNaN(v) ? "–" : v.toFixed(this.def.digits)}`);
    });
    setText(this.readout, parts.join("   "));
  }

  setSize(width: number, height: number): void {
    this.u?.setSize({ width, height });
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
  private readonly plotHeight = 150;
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
