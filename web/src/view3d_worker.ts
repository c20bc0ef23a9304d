// The 3D view rendered off the page's main thread: the page hands over its canvas
// (transferControlToOffscreen) and then sends sizes, poses and camera angles. Without a GPU,
// WebGL is emulated in software and reading its frames back for the page costs more than all
// the plots; here it costs the worker, not the page's frame rate.

import { Scene3D, type CameraPose, type SceneConfig, type ScenePose, type SceneStats } from "./scene3d";

export type ToWorker =
  | { type: "init"; canvas: OffscreenCanvas; width: number; height: number; pixelRatio: number }
  | { type: "config"; config: SceneConfig }
  | { type: "pose"; pose: ScenePose }
  | { type: "camera"; camera: CameraPose }
  | { type: "resize"; width: number; height: number };

export type FromWorker = { type: "ready" } | { type: "error"; message: string } | { type: "rendered"; renders: number; stats: SceneStats };

let scene: Scene3D | null = null;
let scheduled = false;
const post = (m: FromWorker) => (self as unknown as Worker).postMessage(m);

function schedule(): void {
  if (scheduled || !scene) return;
  scheduled = true;
  requestAnimationFrame(() => {
    scheduled = false;
    if (scene?.render()) post({ type: "rendered", renders: scene.renders, stats: scene.stats() });
  });
}

self.onmessage = (ev: MessageEvent<ToWorker>) => {
  const m = ev.data;
  try {
    if (m.type === "init") {
      scene = new Scene3D(m.canvas, m.width, m.height, m.pixelRatio);
      scene.onChange = schedule;
      post({ type: "ready" });
    } else if (!scene) {
      return;
    } else if (m.type === "config") {
      scene.setConfig(m.config);
    } else if (m.type === "pose") {
      scene.update(m.pose);
    } else if (m.type === "camera") {
      scene.setCamera(m.camera);
    } else if (m.type === "resize") {
      scene.resize(m.width, m.height);
    }
    schedule();
  } catch (e) {
    post({ type: "error", message: (e as Error).message });
  }
};
