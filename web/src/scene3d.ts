// The 3D scene of the vehicle in the tank, on any canvas (an OffscreenCanvas in a worker, or
// a page canvas). No DOM here: the page sends sizes, poses and camera angles.
//
// Frames: position NED and the body-to-NED quaternion are drawn in three's axes through
// quat.ts (north x, up y, east z). The desired attitude is a wire ghost at the same place, the
// trail the last 15 s of positions, and a contact turns the vehicle and the nearest wall red.
//
// The vehicle is the snapshots' render mesh (assets/auv.obj, fetched once and scaled per axis to
// the vehicle's box, as render/scene does); until it has loaded, or if it cannot, a box stands in.
// With the thruster model each thruster is a dot at its place with a faint line along its axis
// (from its min to its max thrust) and an arrow of its thrust: the force on the vehicle, its
// length proportional to the thrust (ARROW_AT_LIMIT_M at the layout's largest limit).

import * as THREE from "three";
import objUrl from "../../assets/auv.obj?url";
import mtlText from "../../assets/auv.mtl?raw";
import { fitToBox, parseMtl, parseObj, type Mesh } from "./obj";
import { nedToThree, quatFromEulerDeg, quatNedToThree, type Vec3 } from "./quat";
import { ARROW_AT_LIMIT_M, DEFAULT_CAMERA, TRAIL_MAX, type CameraPose, type SceneConfig, type ScenePose, type SceneStats } from "./scene_shared";

export type { CameraPose, SceneConfig, ScenePose, SceneStats };

interface ThrusterMarks {
  arrow: THREE.Group; // a shaft and a head along its +y, from the thruster's place
  shaft: THREE.Mesh;
  head: THREE.Mesh;
  dir: THREE.Vector3; // three's axes
  thrust: number;
  length: number;
}

const UP = new THREE.Vector3(0, 1, 0);
const SHAFT_R = 0.011;
const HEAD_R = 0.026;
const HEAD_L = 0.06;
// Unit shapes along +y from 0 to 1, scaled per frame.
const SHAFT = new THREE.CylinderGeometry(SHAFT_R, SHAFT_R, 1, 8).translate(0, 0.5, 0);
const HEAD = new THREE.ConeGeometry(HEAD_R, 1, 14).translate(0, 0.5, 0);

export class Scene3D {
  private renderer: THREE.WebGLRenderer;
  private scene = new THREE.Scene();
  private camera = new THREE.PerspectiveCamera(45, 1.6, 0.05, 300);
  private vehicle = new THREE.Group();
  private ghost = new THREE.Group();
  private hullMat = new THREE.MeshStandardMaterial({ color: 0xf2c14e, roughness: 0.55, metalness: 0.1 });
  private meshMat = new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.7, metalness: 0.05 });
  private mesh: Mesh | null = null; // body frame, as in the file
  private meshError = "";
  private meshTriangles = 0;
  private thrusterGroup = new THREE.Group();
  private marks: ThrusterMarks[] = [];
  private arrowPerN = 0;
  /** Something changed without a message from the page (the mesh arrived): render again. */
  onChange: () => void = () => {};
  private tank = new THREE.Group();
  private wallHighlight: THREE.Mesh;
  private trailGeom = new THREE.BufferGeometry();
  private trailPos = new Float32Array(TRAIL_MAX * 3);
  private cfg: SceneConfig = { tankSize: [30, 10, 10], tankCenter: [0, 0, 0], vehicleSize: [0.525, 0.406, 0.395], thrusters: null };
  private cam: CameraPose = { ...DEFAULT_CAMERA };
  private dirty = true;
  renders = 0;

  constructor(canvas: HTMLCanvasElement | OffscreenCanvas, width: number, height: number, pixelRatio: number) {
    // Antialiasing off: without a GPU (software WebGL) it multiplies the cost of every frame.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, powerPreference: "low-power" });
    this.renderer.setPixelRatio(Math.min(pixelRatio, 1.5));
    this.wallHighlight = new THREE.Mesh(
      new THREE.PlaneGeometry(1, 1),
      new THREE.MeshBasicMaterial({ color: 0xff3040, transparent: true, opacity: 0.28, side: THREE.DoubleSide, depthWrite: false }),
    );
    this.wallHighlight.visible = false;
    this.scene.background = new THREE.Color(0x0f2a3d);
    this.scene.add(new THREE.HemisphereLight(0xcfe8ff, 0x203040, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, 8, 4);
    this.scene.add(sun, this.tank, this.vehicle, this.ghost, this.wallHighlight);
    this.trailGeom.setAttribute("position", new THREE.BufferAttribute(this.trailPos, 3));
    this.trailGeom.setDrawRange(0, 0);
    const trail = new THREE.Line(this.trailGeom, new THREE.LineBasicMaterial({ color: 0x7fd1ff, transparent: true, opacity: 0.85 }));
    trail.frustumCulled = false;
    this.scene.add(trail);
    this.setConfig(this.cfg);
    this.resize(width, height);
    void this.loadMesh();
  }

  private async loadMesh(): Promise<void> {
    try {
      const res = await fetch(objUrl);
      if (!res.ok) throw new Error(`GET ${objUrl}: ${res.status}`);
      this.mesh = parseObj(await res.text(), parseMtl(mtlText));
      this.buildVehicle();
    } catch (e) {
      this.meshError = (e as Error).message;
      this.mesh = null;
      this.buildVehicle(); // the stand-in
    }
    this.onChange();
  }

  setConfig(cfg: SceneConfig): void {
    const vehicleChanged = cfg.vehicleSize.join() !== this.cfg.vehicleSize.join() || !this.vehicle.children.length;
    this.cfg = cfg;
    if (vehicleChanged) this.buildVehicle();
    this.buildThrusters();
    this.buildTank();
    this.placeCamera();
  }

  /** The render mesh scaled to the vehicle's box, in three's axes, or null while it loads. */
  private meshObject(): THREE.Mesh | null {
    if (!this.mesh) return null;
    const m: Mesh = { ...this.mesh, positions: this.mesh.positions.slice(), normals: this.mesh.normals.slice() };
    fitToBox(m, this.cfg.vehicleSize);
    // Body (x fwd, y stbd, z down) to three (x, up, z): (x, -z, y), a proper rotation, so the
    // triangles keep their winding.
    const toThree = (a: Float32Array) => {
      const out = new Float32Array(a.length);
      for (let i = 0; i < a.length; i += 3) {
        out[i] = a[i];
        out[i + 1] = -a[i + 2];
        out[i + 2] = a[i + 1];
      }
      return out;
    };
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(toThree(m.positions), 3));
    g.setAttribute("normal", new THREE.BufferAttribute(toThree(m.normals), 3));
    // Kd is a display (sRGB) colour, as the snapshots' renderer shows it; three lights in linear.
    const lin = m.colors.map((c) => (c < 0.04045 ? c * 0.0773993808 : Math.pow(c * 0.9478672986 + 0.0521327014, 2.4)));
    g.setAttribute("color", new THREE.BufferAttribute(lin, 3));
    g.computeBoundingSphere();
    this.meshTriangles = m.triangles;
    return new THREE.Mesh(g, this.meshMat);
  }

  private buildVehicle(): void {
    const [L, W, H] = this.cfg.vehicleSize;
    for (const c of this.vehicle.children) if (c instanceof THREE.Mesh && c.material === this.meshMat) c.geometry.dispose();
    this.vehicle.clear();
    this.ghost.clear();
    this.vehicle.add(this.thrusterGroup);
    const body = this.meshObject();
    if (body) {
      this.vehicle.add(body, new THREE.AxesHelper(Math.max(L, W, H) * 1.1));
    } else {
      this.addStandIn(L, W, H);
    }
    // The ghost: edges only, a little larger, so it shows around the vehicle when they agree.
    const ghostMat = new THREE.LineBasicMaterial({ color: 0x9be7ff, transparent: true, opacity: 0.9 });
    const gHull = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(L * 1.08, H * 1.08, W * 1.08)), ghostMat);
    const gNose = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.ConeGeometry(H * 0.4, L * 0.6, 8)), ghostMat);
    gNose.rotation.z = -Math.PI / 2;
    gNose.position.x = L / 2 + L * 0.3;
    this.ghost.add(gHull, gNose);
    this.dirty = true;
  }

  /** A box with a nose while the mesh loads (or when it cannot be had). */
  private addStandIn(L: number, W: number, H: number): void {
    // Body axes drawn like NED ones: x (forward) → three x, y (starboard) → z, z (down) → −y.
    const hull = new THREE.Mesh(new THREE.BoxGeometry(L, H, W), this.hullMat);
    const nose = new THREE.Mesh(new THREE.ConeGeometry(H * 0.38, L * 0.55, 20), new THREE.MeshStandardMaterial({ color: 0xe0553d }));
    nose.rotation.z = -Math.PI / 2;
    nose.position.x = L / 2 + L * 0.275;
    const top = new THREE.Mesh(new THREE.BoxGeometry(L * 0.35, H * 0.25, W * 0.12), new THREE.MeshStandardMaterial({ color: 0x2b2d42 }));
    top.position.set(-L * 0.1, H / 2 + H * 0.125, 0);
    const stbd = new THREE.Mesh(new THREE.BoxGeometry(L * 0.2, H * 0.1, W * 0.1), new THREE.MeshStandardMaterial({ color: 0x2e8b57 }));
    stbd.position.set(0, 0, W / 2 + W * 0.05); // green on starboard, as at sea
    this.vehicle.add(hull, nose, top, stbd, new THREE.AxesHelper(Math.max(L, W, H) * 0.9));
  }

  /** Dots, axis lines and arrows of the layout (none with the torque box). */
  private buildThrusters(): void {
    for (const c of this.thrusterGroup.children) {
      c.traverse((o) => {
        if (o instanceof THREE.Mesh || o instanceof THREE.Line) {
          if (o.geometry !== SHAFT && o.geometry !== HEAD) o.geometry.dispose();
          (o.material as THREE.Material).dispose();
        }
      });
    }
    this.thrusterGroup.clear();
    this.marks = [];
    const th = this.cfg.thrusters ?? [];
    const biggest = Math.max(1e-9, ...th.map((t) => Math.max(Math.abs(t.min), Math.abs(t.max))));
    this.arrowPerN = ARROW_AT_LIMIT_M / biggest;
    const overlay = (m: THREE.Material) => {
      // Drawn over the hull: the thrusters sit inside the frame.
      m.depthTest = false;
      m.transparent = true;
      return m;
    };
    for (const t of th) {
      const color = new THREE.Color(t.color);
      const p = new THREE.Vector3(...nedToThree(t.pos));
      const d = new THREE.Vector3(...nedToThree(t.dir)).normalize();
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.016, 10, 8), overlay(new THREE.MeshBasicMaterial({ color })));
      dot.position.copy(p);
      dot.renderOrder = 10;
      const axis = new THREE.Line(
        new THREE.BufferGeometry().setFromPoints([p.clone().addScaledVector(d, t.min * this.arrowPerN), p.clone().addScaledVector(d, t.max * this.arrowPerN)]),
        overlay(new THREE.LineBasicMaterial({ color, opacity: 0.2 })),
      );
      axis.renderOrder = 10;
      const mat = overlay(new THREE.MeshBasicMaterial({ color }));
      const shaft = new THREE.Mesh(SHAFT, mat);
      const head = new THREE.Mesh(HEAD, mat);
      shaft.renderOrder = head.renderOrder = 11;
      const arrow = new THREE.Group();
      arrow.add(shaft, head);
      arrow.position.copy(p);
      arrow.visible = false;
      this.thrusterGroup.add(dot, axis, arrow);
      this.marks.push({ arrow, shaft, head, dir: d, thrust: NaN, length: 0 });
    }
    this.dirty = true;
  }

  private showThrust(f: Float32Array | null): void {
    this.marks.forEach((m, i) => {
      const v = f ? f[i] : NaN;
      m.thrust = v;
      const len = Number.isFinite(v) ? Math.abs(v) * this.arrowPerN : 0;
      m.length = len > 0.004 ? len : 0; // under 4 mm (about 0.4 N at 50 N): no arrow
      m.arrow.visible = m.length > 0;
      if (!m.arrow.visible) return;
      m.arrow.quaternion.setFromUnitVectors(UP, v >= 0 ? m.dir : m.dir.clone().negate());
      const head = Math.min(HEAD_L, 0.45 * m.length);
      m.shaft.scale.set(1, m.length - head, 1);
      m.head.position.y = m.length - head;
      m.head.scale.set(head / HEAD_L, head, head / HEAD_L);
    });
  }

  stats(): SceneStats {
    return {
      meshTriangles: this.vehicle.children.some((c) => c instanceof THREE.Mesh && c.material === this.meshMat) ? this.meshTriangles : 0,
      meshError: this.meshError,
      thrusters: this.marks.length,
      arrows: this.marks.map((m) => ({ length: m.length, thrust: m.thrust })),
      arrowMPerN: this.arrowPerN,
    };
  }

  private buildTank(): void {
    this.tank.clear();
    const [sx, sy, sz] = this.cfg.tankSize;
    const c = nedToThree(this.cfg.tankCenter);
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(sx, sz, sy)), new THREE.LineBasicMaterial({ color: 0x8fb8d0 }));
    edges.position.set(c[0], c[1], c[2]);
    const m = Math.max(sx, sy);
    const grid = new THREE.GridHelper(m, Math.max(2, Math.round(m)), 0x4a7590, 0x2b4a5e);
    grid.scale.set(sx / m, 1, sy / m);
    grid.position.set(c[0], c[1] - sz / 2 + 0.001, c[2]);
    const water = new THREE.Mesh(
      new THREE.PlaneGeometry(sx, sy),
      new THREE.MeshBasicMaterial({ color: 0x4fa3d1, transparent: true, opacity: 0.08, side: THREE.DoubleSide, depthWrite: false }),
    );
    water.rotation.x = -Math.PI / 2;
    water.position.set(c[0], c[1] + sz / 2, c[2]);
    this.tank.add(edges, grid, water);
    this.dirty = true;
  }

  update(p: ScenePose): void {
    const v = nedToThree(p.pos);
    this.vehicle.position.set(v[0], v[1], v[2]);
    const q = quatNedToThree(p.q);
    this.vehicle.quaternion.set(q.x, q.y, q.z, q.w).normalize();
    this.ghost.position.copy(this.vehicle.position);
    this.ghost.visible = !!p.setpointDeg;
    if (p.setpointDeg) {
      const g = quatNedToThree(quatFromEulerDeg(p.setpointDeg[0], p.setpointDeg[1], p.setpointDeg[2]));
      this.ghost.quaternion.set(g.x, g.y, g.z, g.w);
    }
    const n = Math.min(p.trail.length / 3, TRAIL_MAX);
    for (let i = 0; i < n; i++) {
      const t = nedToThree([p.trail[3 * i], p.trail[3 * i + 1], p.trail[3 * i + 2]]);
      this.trailPos.set(t, 3 * i);
    }
    (this.trailGeom.getAttribute("position") as THREE.BufferAttribute).needsUpdate = true;
    this.trailGeom.setDrawRange(0, n);
    this.hullMat.color.set(p.contact ? 0xff3040 : 0xf2c14e);
    this.hullMat.emissive.set(p.contact ? 0x550000 : 0x000000);
    this.meshMat.color.set(p.contact ? 0xff6060 : 0xffffff);
    this.meshMat.emissive.set(p.contact ? 0x550000 : 0x000000);
    this.showThrust(p.thrust);
    this.showContactWall(p);
    if (this.cam.follow) this.placeCamera();
    this.dirty = true;
  }

  private showContactWall(p: ScenePose): void {
    const m = this.wallHighlight;
    m.visible = p.contact;
    if (!p.contact) return;
    // The wall nearest the vehicle: the least clearance over the six faces.
    const { tankSize: size, tankCenter: center } = this.cfg;
    let best = Infinity;
    let axis = 0;
    let sign = 1;
    for (let i = 0; i < 3; i++) {
      for (const s of [-1, 1]) {
        const d = size[i] / 2 - s * (p.pos[i] - center[i]);
        if (d < best) [best, axis, sign] = [d, i, s];
      }
    }
    const ned: Vec3 = [center[0], center[1], center[2]];
    ned[axis] += (sign * size[axis]) / 2;
    const c = nedToThree(ned);
    m.position.set(c[0], c[1], c[2]);
    m.rotation.set(0, 0, 0);
    const [sx, sy, sz] = size;
    if (axis === 0) {
      m.rotation.y = Math.PI / 2;
      m.scale.set(sy, sz, 1);
    } else if (axis === 1) {
      m.scale.set(sx, sz, 1);
    } else {
      m.rotation.x = Math.PI / 2;
      m.scale.set(sx, sy, 1);
    }
  }

  setCamera(c: CameraPose): void {
    this.cam = c;
    this.placeCamera();
  }

  private placeCamera(): void {
    const c = this.cam;
    const target = c.follow ? this.vehicle.position.clone() : new THREE.Vector3(...nedToThree(this.cfg.tankCenter));
    const d = c.follow ? c.distance : Math.max(c.distance, Math.max(...this.cfg.tankSize) * 1.1);
    const off = new THREE.Vector3(Math.cos(c.elevation) * Math.cos(c.azimuth), Math.sin(c.elevation), Math.cos(c.elevation) * Math.sin(c.azimuth)).multiplyScalar(d);
    this.camera.position.copy(target).add(off);
    this.camera.lookAt(target);
    this.dirty = true;
  }

  resize(width: number, height: number): void {
    const w = Math.max(50, Math.floor(width));
    const h = Math.max(50, Math.floor(height));
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  render(): boolean {
    if (!this.dirty) return false;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    this.renders++;
    return true;
  }
}
