import { describe, expect, it } from "vitest";
import objText from "../../assets/auv.obj?raw";
import mtlText from "../../assets/auv.mtl?raw";
import { fitToBox, parseMtl, parseObj } from "../src/obj";

describe("the vehicle mesh (assets/auv.obj), read as render/scene reads it", () => {
  const materials = parseMtl(mtlText);
  const mesh = parseObj(objText, materials);

  it("reads every face of the asset with its material's colour", () => {
    expect(mesh.triangles).toBe(4616);
    expect(mesh.positions.length).toBe(4616 * 9);
    expect(mesh.parts.length).toBe(35);
    expect(materials.get("nose")).toEqual([1, 0.42, 0.02]);
    expect(materials.get("foam")).toEqual([0.98, 0.8, 0.08]);
    // some vertex is painted with the foam's colour
    let foam = false;
    for (let i = 0; i < mesh.colors.length && !foam; i += 3) foam = Math.abs(mesh.colors[i + 2] - 0.08) < 1e-6 && Math.abs(mesh.colors[i] - 0.98) < 1e-6;
    expect(foam).toBe(true);
  });

  it("has unit normals (to the file's precision)", () => {
    for (let i = 0; i < mesh.normals.length; i += 3 * 97) {
      expect(Math.hypot(mesh.normals[i], mesh.normals[i + 1], mesh.normals[i + 2])).toBeCloseTo(1, 3); // as written, 4-5 digits
    }
  });

  it("is scaled per axis to span the vehicle's box exactly", () => {
    const m = { ...mesh, positions: mesh.positions.slice(), normals: mesh.normals.slice() };
    const size = [0.525, 0.406, 0.395];
    fitToBox(m, size);
    for (let k = 0; k < 3; k++) {
      let reach = 0;
      for (let i = k; i < m.positions.length; i += 3) reach = Math.max(reach, Math.abs(m.positions[i]));
      expect(reach).toBeCloseTo(size[k] / 2, 5);
    }
  });

  it("splits faces of more corners into fans, gives flat normals where none, refuses unknown statements", () => {
    const quad = parseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", new Map());
    expect(quad.triangles).toBe(2);
    expect(Array.from(quad.normals.slice(0, 3))).toEqual([0, 0, 1]);
    expect(() => parseObj("v 0 0 0\nfoo 1\n", new Map())).toThrow(/line 2: unsupported statement foo/);
    expect(() => parseObj("v 0 0 0\nf 1 2 3\n", new Map())).toThrow(/out of range/);
  });
});
