// Frames (MODEL.md "Frames, units, conventions"): q = [w, x, y, z] maps body to NED,
// v_N = R(q) v_B; NED is x north, y east, z down. three.js is right-handed with y up. The map
// M from NED to three's axes, three = (n, -d, e), is a proper rotation (det M = +1), so a
// rotation R in NED is M R M^T in three's axes, and its quaternion keeps its scalar part
// while its vector part is rotated by M.

export type Vec3 = [number, number, number];
export type Quat = [number, number, number, number]; // w, x, y, z

/** A NED vector (or body vector, with the body axes drawn the same way) in three's axes. */
export function nedToThree(v: Vec3): Vec3 {
  return [v[0], -v[2], v[1]];
}

/** A body-to-NED quaternion as a three.js quaternion (x, y, z, w order of THREE.Quaternion). */
export function quatNedToThree(q: Quat): { x: number; y: number; z: number; w: number } {
  const [w, x, y, z] = q;
  const [tx, ty, tz] = nedToThree([x, y, z]);
  return { x: tx, y: ty, z: tz, w };
}

/** v rotated by the unit quaternion q: R(q) v. */
export function rotate(q: Quat, v: Vec3): Vec3 {
  const [w, x, y, z] = q;
  // t = 2 u x v; v' = v + w t + u x t
  const tx = 2 * (y * v[2] - z * v[1]);
  const ty = 2 * (z * v[0] - x * v[2]);
  const tz = 2 * (x * v[1] - y * v[0]);
  return [
    v[0] + w * tx + (y * tz - z * ty),
    v[1] + w * ty + (z * tx - x * tz),
    v[2] + w * tz + (x * ty - y * tx),
  ];
}

/** Quaternion of the ZYX Euler angles in degrees, R = Rz(ψ) Ry(θ) Rx(φ) (Fossen). */
export function quatFromEulerDeg(phiDeg: number, thetaDeg: number, psiDeg: number): Quat {
  const h = Math.PI / 360;
  const cr = Math.cos(phiDeg * h), sr = Math.sin(phiDeg * h);
  const cp = Math.cos(thetaDeg * h), sp = Math.sin(thetaDeg * h);
  const cy = Math.cos(psiDeg * h), sy = Math.sin(psiDeg * h);
  return [
    cr * cp * cy + sr * sp * sy,
    sr * cp * cy - cr * sp * sy,
    cr * sp * cy + sr * cp * sy,
    cr * cp * sy - sr * sp * cy,
  ];
}
