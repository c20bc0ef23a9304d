// Pictures of the live scene (POST /api/snapshot) and experiment reports: the names, times and
// links the dashboard shows for them. Pure; the panel in snapshot_panel.ts does the DOM.

export const CAMERAS = ["iso", "side", "top", "chase"] as const;
export type Camera = (typeof CAMERAS)[number];

/** The size the dashboard asks for: the server's default, 16:9. */
export const SNAPSHOT_SIZE = "1280x720";

/** X-Auvtune-Sim-Time (seconds, "%.6f"), or null when absent or not a finite number. */
export function parseSimTime(header: string | null): number | null {
  if (header === null || header.trim() === "") return null;
  const t = Number(header);
  return Number.isFinite(t) ? t : null;
}

/** `auvtune-snapshot-t12.345-iso.png`; without a time, `auvtune-snapshot-iso.png`. */
export function snapshotFilename(t: number | null, camera: Camera): string {
  return t === null ? `auvtune-snapshot-${camera}.png` : `auvtune-snapshot-t${t.toFixed(3)}-${camera}.png`;
}

/** The report page of a finished experiment, opened in a tab of its own. */
export function reportPath(id: string): string {
  return `/api/experiments/${encodeURIComponent(id)}/report`;
}

