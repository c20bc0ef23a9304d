// The time-series plots (uPlot), in the terms of the paper's figures: attitude against its
// setpoints (Fig. 5), body and NED angular velocities (Fig. 6), control moments with the
// torque limits (Fig. 7), the geodesic error, and Θ̂ against the nominal values.
//
// Live, every plot shows the last `windowS` seconds of simulation time up to the newest
// sample (so late or bunched batches never make the picture jump). Frozen, they show a copy
// of that window while the simulation runs on; dragging zooms (and freezes), double-click
// zooms back out. All plots share the x range and the cursor. Redrawn at most once per
// animation frame, and only when something changed.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { h, setText } from "./dom";
import { decimate, resample, type PlotData } from "./decimate";
import type { ColumnRing } from "./ring";
import type { Column, KeptRun, Telemetry } from "./telemetry";
import type { Config } from "./protocol";

export interface SeriesDef {
  label: string;
  col: Column;
  color: string;
  dash?: number[];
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
  guides?: (cfg: Config | null) => Guide[];
  yRange?: (min: number, max: number, cfg: Config | null) => [number, number];
  note?: string;
}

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
    guides: (cfg) => {
      const lim = cfg?.controllers.torque_limit ?? 50;
      return [
        { y: lim, color: "#b00020", label: `+${lim} N m limit` },
        { y: -lim, color: "#b00020", label: `−${lim} N m limit` },
      ];
    },
    yRange: (min, max, cfg) => {
      const lim = (cfg?.controllers.torque_limit ?? 50) * 1.12;
      return [Math.min(min, -lim), Math.max(max, lim)];
    },
  },
  {
    key: "rates", title: "Body angular velocity ω_B (Fig. 6)", unit: "rad/s", digits: 4,
    series: [
      { label: "p", col: "p", color: RED, overlay: true },
      { label: "q", col: "q", color: GREEN, overlay: true },
      { label: "r", col: "r", color: BLUE, overlay: true },
    ],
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
  onScreen = true; // inside the viewport (plots scrolled away are not drawn)
  stale = false; // data changed while it was not drawn
  hidden = new Set<number>(); // series numbers the user switched off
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
    this.cols = d.series.map((s) => this.board.tm.col(s.col));
    const series: uPlot.Series[] = [{ label: "t" }];
    d.series.forEach((s, i) => {
      series.push({ label: s.label, stroke: s.color, width: 1, dash: s.dash, show: !this.hidden.has(i + 1), points: { show: false } });
    });
    this.overlays.forEach((o, k) => {
      const runIndex = runs.indexOf(o.run);
      series.push({
        label: `${o.def.label} #${o.run.id}`, stroke: withAlpha(o.def.color, 0.55), width: 1.25,
        dash: OVERLAY_DASH[runIndex % OVERLAY_DASH.length], points: { show: false },
        show: !this.hidden.has(d.series.length + k + 1),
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
      if (s.dash) sw.classList.add("dashed");
      const chip = h("button", { type: "button", class: "chip", title: "show or hide" }, sw, String(s.label));
      chip.classList.toggle("off", this.hidden.has(i));
      chip.addEventListener("click", () => {
        const show = this.hidden.has(i);
        if (show) this.hidden.delete(i);
        else this.hidden.add(i);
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
    if (!u || !this.visible) return;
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
    this.def.series.forEach((s, k) => {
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
    for (const p of this.plots) p.build(this.width(), this.plotHeight, this.overlayRuns);
    this.dirty = true;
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
    p.root.classList.toggle("hidden", !on);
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
