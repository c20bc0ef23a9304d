// What the page and the 3D scene (scene3d.ts, perhaps in a worker) exchange; no three.js
// here, so the page's bundle does not need it.

import type { Quat, Vec3 } from "./quat";

export const TRAIL_MAX = 300;

export interface SceneConfig {
  tankSize: Vec3;
  tankCenter: Vec3;
  vehicleSize: Vec3;
}

export interface ScenePose {
  pos: Vec3;
  q: Quat;
  contact: boolean;
  setpointDeg: Vec3 | null;
  trail: Float32Array; // NED x, y, z per point
}

/** Camera on a sphere around a target: the vehicle (follow) or the tank's centre. */
export interface CameraPose {
  azimuth: number; // rad, about three's up axis
  elevation: number; // rad above the horizontal
  distance: number; // m
  follow: boolean;
}

export const DEFAULT_CAMERA: CameraPose = { azimuth: 2.46, elevation: 0.4, distance: 3.2, follow: true };

