// What the page and the 3D scene (scene3d.ts, perhaps in a worker) exchange; no three.js
// here, so the page's bundle does not need it.

import type { Quat, Vec3 } from "./quat";

export const TRAIL_MAX = 300;

/** A thruster of the layout (shared/PLANT.md 6), body frame. */
export interface SceneThruster {
  pos: Vec3; // m
  dir: Vec3; // unit: the force of a positive thrust
  min: number; // N
  max: number;
  color: string;
}

export interface SceneConfig {
  tankSize: Vec3;
  tankCenter: Vec3;
  vehicleSize: Vec3;
  /** The layout when the plant's actuators are thrusters, else null (the torque box). */
  thrusters: SceneThruster[] | null;
}

export interface ScenePose {
  pos: Vec3;
  q: Quat;
  contact: boolean;
  setpointDeg: Vec3 | null;
  trail: Float32Array; // NED x, y, z per point
  thrust: Float32Array | null; // N per thruster, NaN where not streamed
}

/** What the scene draws, for the page's tests and labels. */
export interface SceneStats {
  meshTriangles: number; // the vehicle mesh (0 while it loads, or the primitive stand-in)
  meshError: string;
  thrusters: number;
  /** Per thruster: the arrow's length (m; 0 when hidden) and the thrust it shows (N). */
  arrows: { length: number; thrust: number }[];
  /** Arrow length per newton (m/N): ARROW_AT_LIMIT_M over the layout's largest |limit|. */
  arrowMPerN: number;
}

/** Arrow length at the largest thrust limit of the layout (m); lengths are proportional to thrust. */
export const ARROW_AT_LIMIT_M = 0.8;

/** Camera on a sphere around a target: the vehicle (follow) or the tank's centre. */
export interface CameraPose {
  azimuth: number; // rad, about three's up axis
  elevation: number; // rad above the horizontal
  distance: number; // m
  follow: boolean;
}

export const DEFAULT_CAMERA: CameraPose = { azimuth: 2.46, elevation: 0.4, distance: 2.4, follow: true };

