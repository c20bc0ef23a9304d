// The Snapshot panel: a picture of the live scene rendered by the server (POST /api/snapshot),
// shown with the simulation time it pictures and a download link.

import { apiBlob, ApiError } from "./api";
import { ErrorLine, h } from "./dom";
import { CAMERAS, parseSimTime, snapshotFilename, SNAPSHOT_SIZE, type Camera } from "./pictures";

/**
 * A data: URL of the PNG. The page's CSP is `img-src 'self' data:`, which blocks blob: URLs
 * in an <img>; data: is allowed (and serves the download link as well).
 */
function dataUrl(blob: Blob): Promise<string> {
  return new Promise((resolve, reject) => {
    const r = new FileReader();
    r.onload = () => resolve(String(r.result));
    r.onerror = () => reject(r.error ?? new Error("could not read the picture"));
    r.readAsDataURL(blob);
  });
}

function snapshotError(e: unknown): string {
  if (e instanceof ApiError) {
    if (e.status === 503) return `the server is busy: ${e.message}; try again in a moment`;
    if (e.status === 0) return e.message;
    return `snapshot refused${e.field ? ` (${e.field})` : ""}: ${e.message}`;
  }
  return `snapshot failed: ${String(e)}`;
}

export class SnapshotPanel {
  readonly root: HTMLElement;
  private readonly camera: HTMLSelectElement;
  private readonly take: HTMLButtonElement;
  private readonly status: HTMLElement;
  private readonly errors = new ErrorLine();
  private readonly img: HTMLImageElement;
  private readonly caption: HTMLElement;
  private readonly download: HTMLAnchorElement;
  private readonly figure: HTMLElement;

  constructor() {
    this.camera = h("select", { id: "snap-camera", "aria-label": "camera" }, ...CAMERAS.map((c) => h("option", { value: c }, c)));
    this.take = h("button", { type: "button", id: "snap-take", title: `render the live scene on the server (${SNAPSHOT_SIZE})` }, "Snapshot");
    this.take.addEventListener("click", () => void this.shoot());
    this.status = h("span", { class: "status", id: "snap-status" });
    this.img = h("img", { id: "snap-img", class: "snapshot", alt: "snapshot of the live scene" });
    this.caption = h("span", { id: "snap-caption" });
    this.download = h("a", { id: "snap-download" }, "download PNG");
    this.figure = h("figure", { class: "snapshot hidden" }, this.img, h("figcaption", {}, this.caption, " ", this.download));
    this.root = h(
      "section", { class: "panel snapshot-panel", id: "snapshot-panel" },
      h("h2", {}, "Snapshot"),
      h("div", { class: "row" }, h("label", { for: "snap-camera", class: "lbl" }, "camera"), this.camera, this.take, this.status),
      this.errors.el,
      this.figure,
    );
  }

  private async shoot(): Promise<void> {
    const camera = this.camera.value as Camera;
    this.errors.clear();
    this.take.disabled = true; // one at a time: the server queues at most eight
    this.status.textContent = "rendering…";
    const t0 = performance.now();
    try {
      const { blob, headers } = await apiBlob("POST", "/api/snapshot", { camera, size: SNAPSHOT_SIZE });
      const t = parseSimTime(headers.get("X-Auvtune-Sim-Time"));
      const url = await dataUrl(blob);
      this.img.src = url;
      this.download.href = url;
      this.download.download = snapshotFilename(t, camera);
      this.caption.textContent = `${t === null ? "t unknown" : `t = ${t.toFixed(3)} s`}, ${camera} camera, ${SNAPSHOT_SIZE.replace("x", " × ")}`;
      this.figure.classList.remove("hidden");
      this.status.textContent = `${(performance.now() - t0).toFixed(0)} ms`;
    } catch (e) {
      this.errors.show(snapshotError(e));
      this.status.textContent = "";
    } finally {
      this.take.disabled = false;
    }
  }
}
