// The vehicle's render mesh (assets/auv.obj and auv.mtl, written by scripts/make_auv_mesh.py)
// for the live 3D view: the same file, read the same way as the snapshots' renderer reads it
// (render/scene/obj_mesh.cpp): triangles with normals, one colour (Kd) per material, fans for
// faces of more corners, flat normals where a face has none; then scaled per axis to span the
// vehicle's box exactly (fit_mesh_to_box). Body axes: x forward, y starboard, z down. No three.js
// here, so that it is tested in Node.

export type Rgb = [number, number, number];

export interface Mesh {
  /** Three vertices per triangle, body frame (m): x, y, z each. */
  positions: Float32Array;
  normals: Float32Array;
  colors: Float32Array; // 0..1
  triangles: number;
  parts: string[]; // `o` / `g` names in file order
}

export const DEFAULT_RGB: Rgb = [0.7, 0.7, 0.7];

/** `newmtl` and `Kd`; every other statement is skipped. */
export function parseMtl(text: string): Map<string, Rgb> {
  const out = new Map<string, Rgb>();
  let current: string | null = null;
  for (const raw of text.split(/\r?\n/)) {
    const line = raw.trim();
    if (!line || line.startsWith("#")) continue;
    const [cmd, ...rest] = line.split(/\s+/);
    if (cmd === "newmtl") {
      current = rest.join(" ");
      out.set(current, DEFAULT_RGB);
    } else if (cmd === "Kd" && current !== null) {
      const c = rest.slice(0, 3).map(Number);
      if (c.length !== 3 || c.some((x) => !Number.isFinite(x))) throw new Error(`material ${current}: Kd needs three numbers`);
      out.set(current, c as Rgb);
    }
  }
  return out;
}

/** The subset make_auv_mesh.py writes: v, vn, f, o, g, usemtl, mtllib (vt and s are ignored). */
export function parseObj(text: string, materials: Map<string, Rgb>): Mesh {
  const v: number[] = [];
  const vn: number[] = [];
  const pos: number[] = [];
  const nor: number[] = [];
  const col: number[] = [];
  const parts: string[] = [];
  let rgb: Rgb = DEFAULT_RGB;
  const lines = text.split(/\r?\n/);
  const index = (s: string, n: number, line: number): number => {
    const i = Number(s);
    if (!Number.isInteger(i) || i === 0) throw new Error(`line ${line}: bad index ${s}`);
    const k = i > 0 ? i - 1 : n + i;
    if (k < 0 || k >= n) throw new Error(`line ${line}: index ${s} out of range`);
    return k;
  };
  for (let ln = 0; ln < lines.length; ln++) {
    const line = lines[ln].trim();
    if (!line || line.startsWith("#")) continue;
    const [cmd, ...rest] = line.split(/\s+/);
    switch (cmd) {
      case "v":
        v.push(Number(rest[0]), Number(rest[1]), Number(rest[2]));
        break;
      case "vn":
        vn.push(Number(rest[0]), Number(rest[1]), Number(rest[2]));
        break;
      case "o":
      case "g":
        parts.push(rest.join(" "));
        break;
      case "usemtl":
        rgb = materials.get(rest.join(" ")) ?? DEFAULT_RGB;
        break;
      case "f": {
        const corners = rest.map((c) => {
          const [a, , b] = c.split("/");
          return { p: index(a, v.length / 3, ln + 1), n: b ? index(b, vn.length / 3, ln + 1) : -1 };
        });
        if (corners.length < 3) throw new Error(`line ${ln + 1}: a face needs three corners`);
        for (let k = 1; k + 1 < corners.length; k++) {
          const tri = [corners[0], corners[k], corners[k + 1]];
          const P = tri.map((c) => [v[3 * c.p], v[3 * c.p + 1], v[3 * c.p + 2]]);
          let flat: number[] | null = null;
          for (let j = 0; j < 3; j++) {
            pos.push(...P[j]);
            if (tri[j].n >= 0) {
              nor.push(vn[3 * tri[j].n], vn[3 * tri[j].n + 1], vn[3 * tri[j].n + 2]);
            } else {
              flat ??= flatNormal(P[0], P[1], P[2]);
              nor.push(...flat);
            }
            col.push(...rgb);
          }
        }
        break;
      }
      case "mtllib":
      case "vt":
      case "s":
        break;
      default:
        throw new Error(`line ${ln + 1}: unsupported statement ${cmd}`);
    }
  }
  return { positions: new Float32Array(pos), normals: new Float32Array(nor), colors: new Float32Array(col), triangles: pos.length / 9, parts };
}

function flatNormal(a: number[], b: number[], c: number[]): number[] {
  const u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
  const w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
  const n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
  const l = Math.hypot(n[0], n[1], n[2]) || 1;
  return [n[0] / l, n[1] / l, n[2] / l];
}

/** Scales the mesh per axis so that it spans `size` (the vehicle box, m) about the origin. */
export function fitToBox(m: Mesh, size: readonly number[]): void {
  const reach = [0, 0, 0];
  for (let i = 0; i < m.positions.length; i += 3) for (let k = 0; k < 3; k++) reach[k] = Math.max(reach[k], Math.abs(m.positions[i + k]));
  if (reach.some((r) => !(r > 1e-6))) throw new Error("the vehicle mesh is flat along a body axis");
  const s = reach.map((r, k) => size[k] / 2 / r);
  for (let i = 0; i < m.positions.length; i += 3) {
    for (let k = 0; k < 3; k++) m.positions[i + k] *= s[k];
    // Normals go with the inverse transpose of the (diagonal) scale.
    const n = [m.normals[i] / s[0], m.normals[i + 1] / s[1], m.normals[i + 2] / s[2]];
    const l = Math.hypot(n[0], n[1], n[2]) || 1;
    for (let k = 0; k < 3; k++) m.normals[i + k] = n[k] / l;
  }
}
