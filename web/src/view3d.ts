// The 3D view's place on the page: its canvas, label, camera drag and wheel, and the scene
// (scene3d.ts) rendered in a worker where the browser can (OffscreenCanvas), else here.

import { h } from "./dom";
import { DEFAULT_CAMERA, TRAIL_MAX, type CameraPose, type SceneConfig, type ScenePose, type SceneStats } from "./scene_shared";
import { THRUSTER_COLORS } from "./plant";
import type { Scene3D } from "./scene3d";
import type { Config } from "./protocol";
import type { Pose } from "./telemetry";
import type { Vec3 } from "./quat";
import type { FromWorker, ToWorker } from "./view3d_worker";

export class View3D {
  readonly root: HTMLElement;
  canvas: HTMLCanvasElement;
  available = false;
  reason = "";
  mode: "worker" | "page" | "none" = "none";
  renders = 0;
  /** What the scene drew last (mesh, thrust arrows), for the tests. */
  stats: SceneStats | null = null;
  private worker: Worker | null = null;
  private local: Scene3D | null = null;
  private cam: CameraPose = { ...DEFAULT_CAMERA };
  private readonly label: HTMLElement;
  private readonly trail = new Float32Array(TRAIL_MAX * 3);

  constructor(host: HTMLElement) {
    this.label = h("div", { class: "view-label" });
    this.canvas = h("canvas", { class: "view-canvas", "aria-label": "3D view of the vehicle in the tank" });
    this.root = h("div", { class: "view3d" }, this.canvas, this.label);
    host.append(this.root);
    const w = this.root.clientWidth || 460;
    const hh = this.root.clientHeight || 290;
    try {
      if (typeof this.canvas.transferControlToOffscreen === "function" && typeof OffscreenCanvas !== "undefined") {
        const off = this.canvas.transferControlToOffscreen();
        this.worker = new Worker(new URL("./view3d_worker.ts", import.meta.url), { type: "module" });
        this.worker.onmessage = (ev: MessageEvent<FromWorker>) => {
          const m = ev.data;
          if (m.type === "rendered") {
            this.renders = m.renders;
            this.stats = m.stats;
          }
          if (m.type === "error") this.fallBack(m.message);
        };
        this.worker.onerror = (e) => this.fallBack(e.message);
        this.send({ type: "init", canvas: off, width: w, height: hh, pixelRatio: devicePixelRatio }, [off]);
        this.mode = "worker";
        this.available = true;
      } else {
        void this.startLocal("this browser has no OffscreenCanvas");
      }
    } catch (e) {
      this.fail(`3D view unavailable: WebGL could not start (${(e as Error).message})`);
    }
    new ResizeObserver(() => this.resize()).observe(this.root);
    this.bindCamera();
  }

  /** The worker could not render: try on the page, with a fresh canvas (the old one is the worker's). */
  private fallBack(why: string): void {
    if (this.mode !== "worker") return;
    this.worker?.terminate();
    this.worker = null;
    const fresh = h("canvas", { class: "view-canvas", "aria-label": "3D view of the vehicle in the tank" });
    this.canvas.replaceWith(fresh);
    this.canvas = fresh;
    this.bindCamera();
    void this.startLocal(why);
  }

  /** three.js on the page (loaded only when needed: the worker has its own copy). */
  private async startLocal(why: string): Promise<void> {
    this.mode = "none";
    try {
      const { Scene3D } = await import("./scene3d");
      this.local = new Scene3D(this.canvas, this.root.clientWidth || 460, this.root.clientHeight || 290, devicePixelRatio);
      this.mode = "page";
      this.available = true;
      if (this.lastConfig) this.local.setConfig(this.lastConfig);
      this.pushCamera();
    } catch (e) {
      this.fail(`3D view unavailable: ${why}; WebGL on the page: ${(e as Error).message}`);
    }
  }

  private lastConfig: SceneConfig | null = null;

  private fail(reason: string): void {
    this.available = false;
    this.reason = reason;
    this.mode = "none";
    this.worker?.terminate();
    this.worker = null;
    this.local = null;
    this.canvas.classList.add("hidden");
    if (!this.root.querySelector(".no-webgl")) this.root.append(h("p", { class: "no-webgl" }, reason));
  }

  private send(m: ToWorker, transfer: Transferable[] = []): void {
    this.worker?.postMessage(m, transfer);
  }

  setConfig(cfg: Config): void {
    const act = cfg.plant?.actuators;
    const thrusters = act?.model === "thrusters"
      ? act.thrusters.map((t, i) => ({ pos: t.position_m, dir: t.direction, min: t.min_N, max: t.max_N, color: THRUSTER_COLORS[i % THRUSTER_COLORS.length] }))
      : null;
    const config: SceneConfig = { tankSize: cfg.tank.size as Vec3, tankCenter: cfg.tank.center as Vec3, vehicleSize: cfg.vehicle.size as Vec3, thrusters };
    this.lastConfig = config;
    if (this.worker) this.send({ type: "config", config });
    this.local?.setConfig(config);
  }

  /** The newest pose, the setpoint (degrees) and the trail (NED). */
  update(pose: Pose, setpointDeg: Vec3 | null, trail: readonly Vec3[]): void {
    if (!this.available) return;
    const n = Math.min(trail.length, TRAIL_MAX);
    for (let i = 0; i < n; i++) this.trail.set(trail[trail.length - n + i], 3 * i);
    const thrust = this.lastConfig?.thrusters ? pose.thrust : null;
    const p: ScenePose = { pos: pose.pos, q: pose.q, contact: pose.contact, setpointDeg, trail: this.trail.slice(0, 3 * n), thrust };
    if (this.worker) this.send({ type: "pose", pose: p });
    this.local?.update(p);
    this.label.textContent = `t ${pose.t.toFixed(2)} s   NED (${pose.pos.map((v) => v.toFixed(2)).join(", ")}) m` + (pose.contact ? "   CONTACT" : "");
    this.label.classList.toggle("contact", pose.contact);
  }

  setFollow(on: boolean): void {
    this.cam = on ? { ...DEFAULT_CAMERA } : { azimuth: 2.3, elevation: 0.6, distance: 0, follow: false };
    this.pushCamera();
  }

  private pushCamera(): void {
    if (this.worker) this.send({ type: "camera", camera: { ...this.cam } });
    this.local?.setCamera({ ...this.cam });
  }

  // Drag turns the camera about its target, the wheel moves it in and out.
  private bindCamera(): void {
    let last: { x: number; y: number } | null = null;
    this.canvas.addEventListener("pointerdown", (e) => {
      last = { x: e.clientX, y: e.clientY };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener("pointermove", (e) => {
      if (!last) return;
      this.cam.azimuth += (e.clientX - last.x) * 0.01;
      this.cam.elevation = Math.max(-1.45, Math.min(1.45, this.cam.elevation + (e.clientY - last.y) * 0.01));
      last = { x: e.clientX, y: e.clientY };
      this.pushCamera();
    });
    const end = () => (last = null);
    this.canvas.addEventListener("pointerup", end);
    this.canvas.addEventListener("pointercancel", end);
    this.canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      const base = this.cam.distance || 40;
      this.cam.distance = Math.max(0.8, Math.min(120, base * Math.exp(e.deltaY * 0.001)));
      this.pushCamera();
    }, { passive: false });
  }

  private resize(): void {
    const w = this.root.clientWidth;
    const hh = this.root.clientHeight;
    if (this.worker) this.send({ type: "resize", width: w, height: hh });
    this.local?.resize(w, hh);
  }

  /** Page-side rendering only; the worker renders on its own frames. */
  render(): boolean {
    if (!this.local) return false;
    const drew = this.local.render();
    if (drew) {
      this.renders = this.local.renders;
      this.stats = this.local.stats();
    }
    return drew;
  }
}
