// The Analysis panel's figures: the pole map (the s-plane on a signed-log scale, a small canvas
// of its own: uPlot has no scatter with two log-like axes through zero) and the Bode plot of the
// three loops broken at the actuators (uPlot, log ω), with the margins marked.

import uPlot from "uplot";
import { AXES, polePoints, symlog, type Analysis, type Pole } from "./analysis";

export const AXIS_COLOR: Record<string, string> = { roll: "#d1495b", pitch: "#2e8b57", yaw: "#3b6fd8" };
const OTHER = "#6b7280";
const BAD = "#c0262d";

/** The ticks of a signed-log axis within [lo, hi] (scaled values): 0, ±1, ±10, ... */
function symTicks(lo: number, hi: number): number[] {
  const out = [0];
  for (let d = 0; d <= 5; d++) for (const s of [-1, 1]) {
    const v = s * 10 ** d;
    if (symlog(v) >= lo && symlog(v) <= hi) out.push(v);
  }
  return out;
}

/** The ticks that keep `minPx` apart at `pos`: 0 first, then the decades from the largest. */
function spaced(ticks: number[], pos: (v: number) => number, minPx: number): number[] {
  const order = [...ticks].sort((a, b) => (a === 0 ? -1 : b === 0 ? 1 : Math.abs(b) - Math.abs(a)));
  const kept: number[] = [];
  for (const v of order) if (kept.every((k) => Math.abs(pos(k) - pos(v)) >= minPx)) kept.push(v);
  return kept;
}

function tickLabel(v: number): string {
  const a = Math.abs(v);
  return (v < 0 ? "−" : "") + (a >= 1000 ? `${a / 1000}k` : String(a));
}

/** Draws the closed-loop poles on `canvas` (CSS size w x h); returns the points drawn. */
export function drawPoleMap(canvas: HTMLCanvasElement, poles: Pole[], w: number, h: number): number {
  const dpr = globalThis.devicePixelRatio || 1;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  const ctx = canvas.getContext("2d");
  if (!ctx) return 0;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  const pts = polePoints(poles);
  // The right half-plane always shows a little, so that its edge (the jω axis) is in view.
  const xs = pts.map((p) => symlog(p.re)), ys = pts.map((p) => Math.abs(symlog(p.im)));
  const x0 = Math.min(-0.5, ...xs) - 0.15, x1 = Math.max(0.5, ...xs) + 0.15;
  const yMax = Math.max(0.6, ...ys) + 0.15;
  const pad = { l: 34, r: 8, t: 8, b: 26 };
  const X = (v: number) => pad.l + ((symlog(v) - x0) / (x1 - x0)) * (w - pad.l - pad.r);
  const Y = (v: number) => pad.t + ((yMax - symlog(v)) / (2 * yMax)) * (h - pad.t - pad.b);
  // The unstable half-plane, shaded.
  ctx.fillStyle = "rgba(192, 38, 45, 0.07)";
  ctx.fillRect(X(0), pad.t, w - pad.r - X(0), h - pad.t - pad.b);
  ctx.font = "11px sans-serif";
  ctx.strokeStyle = "#e6e6e6";
  ctx.fillStyle = "#555";
  ctx.lineWidth = 1;
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (const v of spaced(symTicks(x0, x1), X, 24)) {
    ctx.beginPath();
    ctx.moveTo(X(v) + 0.5, pad.t);
    ctx.lineTo(X(v) + 0.5, h - pad.b);
    ctx.stroke();
    ctx.fillText(tickLabel(v), X(v), h - pad.b + 3);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const v of spaced(symTicks(-yMax, yMax), Y, 14)) {
    ctx.beginPath();
    ctx.moveTo(pad.l, Y(v) + 0.5);
    ctx.lineTo(w - pad.r, Y(v) + 0.5);
    ctx.stroke();
    ctx.fillText(tickLabel(v), pad.l - 3, Y(v));
  }
  ctx.strokeStyle = "#9aa4b1";
  ctx.beginPath();
  ctx.moveTo(X(0) + 0.5, pad.t);
  ctx.lineTo(X(0) + 0.5, h - pad.b);
  ctx.stroke();
  ctx.fillStyle = "#555";
  ctx.textAlign = "right";
  ctx.textBaseline = "bottom";
  ctx.fillText("Re s [1/s] (signed log)", w - pad.r, h - 1);
  ctx.textAlign = "left";
  ctx.textBaseline = "top";
  ctx.fillText("Im s", pad.l + 3, pad.t + 1);
  // The poles as crosses, in their axis's colour; an unstable one larger, in red, ringed.
  ctx.lineWidth = 2;
  for (const p of pts) {
    const cx = X(p.re), cy = Y(p.im), r = p.unstable ? 6 : 4;
    ctx.strokeStyle = p.unstable ? BAD : AXIS_COLOR[p.group] ?? OTHER;
    ctx.beginPath();
    ctx.moveTo(cx - r, cy - r);
    ctx.lineTo(cx + r, cy + r);
    ctx.moveTo(cx - r, cy + r);
    ctx.lineTo(cx + r, cy - r);
    ctx.stroke();
    if (p.unstable) {
      ctx.beginPath();
      ctx.arc(cx, cy, r + 3, 0, 2 * Math.PI);
      ctx.stroke();
    }
  }
  return pts.length;
}

/** The Bode plot: |L| (dB) and the phase of L (deg) of the three axes against ω on a log scale. */
export class BodePlot {
  private mag: uPlot | null = null;
  private phase: uPlot | null = null;
  private a: Analysis | null = null;

  constructor(private readonly host: HTMLElement) {}

  // The margins on both plots: 0 dB and −180° lines, and at each axis's gain crossover (solid)
  // and phase crossover (dashed) a vertical line in its colour.
  private marks(which: "mag" | "phase") {
    return (u: uPlot) => {
      const a = this.a;
      if (!a) return;
      const ctx = u.ctx;
      const { left, top, width, height } = u.bbox;
      const dpr = devicePixelRatio;
      ctx.save();
      ctx.lineWidth = dpr;
      const y = Math.round(u.valToPos(which === "mag" ? 0 : -180, "y", true)) + 0.5;
      if (y >= top && y <= top + height) {
        ctx.strokeStyle = "#444";
        ctx.setLineDash([6 * dpr, 4 * dpr]);
        ctx.beginPath();
        ctx.moveTo(left, y);
        ctx.lineTo(left + width, y);
        ctx.stroke();
      }
      for (const l of a.loops) {
        ctx.strokeStyle = AXIS_COLOR[l.axis];
        for (const [w, dash] of [[l.crossover_w_radps, []], [l.gain_margin_w_radps, [3 * dpr, 3 * dpr]]] as [number | null, number[]][]) {
          if (w === null) continue;
          const x = Math.round(u.valToPos(w, "x", true)) + 0.5;
          if (x < left || x > left + width) continue;
          ctx.setLineDash(dash);
          ctx.beginPath();
          ctx.moveTo(x, top);
          ctx.lineTo(x, top + height);
          ctx.stroke();
        }
      }
      ctx.restore();
    };
  }

  private make(which: "mag" | "phase", width: number): uPlot {
    const label = which === "mag" ? "|L| [dB]" : "∠L [deg]";
    return new uPlot({
      width, height: which === "mag" ? 170 : 150,
      legend: { show: which === "mag", live: false },
      series: [{ label: "ω [rad/s]" }, ...AXES.map((ax) => ({ label: ax, stroke: AXIS_COLOR[ax], width: 1.5, points: { show: false } }))],
      scales: { x: { time: false, distr: 3 } },
      axes: [
        { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 30, label: which === "phase" ? "ω [rad/s]" : undefined, labelSize: 14, values: (_u, vals) => vals.map((v) => (v == null ? "" : `${+v.toPrecision(2)}`)) },
        { stroke: "#555", grid: { stroke: "#e6e6e6" }, ticks: { stroke: "#ccc" }, size: 52, label, labelSize: 14 },
      ],
      cursor: { y: false, drag: { x: false, y: false } },
      hooks: { draw: [this.marks(which)] },
    }, [[], [], [], []], this.host);
  }

  /** Shows the analysis' loops (the three share one frequency grid). */
  set(a: Analysis): void {
    this.a = a;
    const width = Math.max(300, this.host.clientWidth || 480);
    this.mag ??= this.make("mag", width);
    this.phase ??= this.make("phase", width);
    const w = a.loops[0]?.bode.w_radps ?? [];
    const col = (f: (l: Analysis["loops"][number]) => number[]) =>
      AXES.map((ax) => {
        const l = a.loops.find((q) => q.axis === ax);
        return l ? f(l).map((v) => (Number.isFinite(v) ? v : null)) : w.map(() => null);
      });
    this.mag.setData([w, ...col((l) => l.bode.magnitude_db)] as uPlot.AlignedData);
    this.phase.setData([w, ...col((l) => l.bode.phase_deg)] as uPlot.AlignedData);
  }
}
