#!/usr/bin/env python3
"""Writes assets/auv.obj and assets/auv.mtl: the render mesh of the six-thruster AUV.

Standard library only, deterministic (no randomness, fixed number formatting), so re-running it
reproduces the committed files byte for byte. Usage: scripts/make_auv_mesh.py [assets_dir]

Body axes as in the engine: x forward, y starboard, z down, metres, origin at the centre of the
0.525 x 0.406 x 0.395 m collision box (config/vehicle.json), which every part stays inside.
The layout follows Table 1 of the paper (four horizontal and two vertical thrusters on an open
frame): a BlueROV-like cage of round rails with skids, a main pressure hull ending in an orange
nose ring and a camera dome (the front), a battery tube under it, two yellow buoyancy pontoons
on top, four ducted horizontal thrusters vectored at 45 degrees at the corners and two ducted
vertical thrusters between the pontoon halves.

Each part is an OBJ group with one `usemtl`; the colours live in auv.mtl as `Kd` (the renderer
reads only `Kd`).
"""
import math
import os
import sys

SIZE_M = (0.525, 0.406, 0.395)  # collision box L x W x H; the mesh must fit inside it

MATERIALS = [  # name, Kd (linear-ish sRGB the renderer uses as is), what it is
    ("frame", (0.62, 0.64, 0.68), "aluminium rails of the cage"),
    ("skid", (0.10, 0.10, 0.11), "black plastic skids and side plates"),
    ("hull", (0.92, 0.92, 0.90), "main pressure hull"),
    ("endcap", (0.55, 0.57, 0.60), "aluminium end caps and flanges"),
    ("nose", (1.00, 0.42, 0.02), "orange nose ring: marks the front"),
    ("dome", (0.62, 0.86, 0.98), "acrylic camera dome"),
    ("camera", (0.05, 0.05, 0.06), "camera behind the dome"),
    ("battery", (0.30, 0.32, 0.36), "battery tube"),
    ("foam", (0.98, 0.80, 0.08), "buoyancy foam: marks the top"),
    ("duct", (0.16, 0.17, 0.19), "thruster ducts"),
    ("hub", (0.75, 0.76, 0.78), "thruster motor hubs"),
    ("propeller", (0.20, 0.45, 0.85), "propeller blades"),
]


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a):
    n = math.sqrt(dot(a, a))
    return scale(a, 1.0 / n)


def basis(axis):
    """Two unit vectors orthogonal to `axis` (and to each other), right-handed with it."""
    a = unit(axis)
    helper = (0.0, 0.0, 1.0) if abs(a[2]) < 0.9 else (1.0, 0.0, 0.0)
    u = unit(cross(a, helper))
    v = cross(a, u)
    return a, u, v


class Mesh:
    """Triangles with per-corner normals, grouped by part; quads are split on write."""

    def __init__(self):
        self.v = []
        self.vn = []
        self.groups = []  # (name, material, [faces]); a face is [(vi, ni), ...], 1-based

    def group(self, name, material):
        self.groups.append((name, material, []))

    def vert(self, p):
        self.v.append(p)
        return len(self.v)

    def normal(self, n):
        self.vn.append(unit(n))
        return len(self.vn)

    def face(self, corners):
        """corners: [(position, normal)], counter-clockwise seen from outside."""
        self.groups[-1][2].append([(self.vert(p), self.normal(n)) for p, n in corners])

    # --- primitives; all outward faces are counter-clockwise seen from outside ---

    def cylinder(self, p0, p1, r, segs=16, cap0=True, cap1=True):
        a, u, v = basis(sub(p1, p0))
        ring = [add(scale(u, math.cos(2 * math.pi * i / segs)),
                    scale(v, math.sin(2 * math.pi * i / segs))) for i in range(segs)]
        for i in range(segs):
            j = (i + 1) % segs
            self.face([(add(p0, scale(ring[i], r)), ring[i]), (add(p0, scale(ring[j], r)), ring[j]),
                       (add(p1, scale(ring[j], r)), ring[j]), (add(p1, scale(ring[i], r)), ring[i])])
        if cap0:
            self.face([(add(p0, scale(ring[i], r)), scale(a, -1)) for i in reversed(range(segs))])
        if cap1:
            self.face([(add(p1, scale(ring[i], r)), a) for i in range(segs)])

    def duct(self, p0, p1, r_out, r_in, segs=20):
        """An open tube: outer and inner walls and the two annular rims (a thruster duct)."""
        a, u, v = basis(sub(p1, p0))
        ring = [add(scale(u, math.cos(2 * math.pi * i / segs)),
                    scale(v, math.sin(2 * math.pi * i / segs))) for i in range(segs)]
        for i in range(segs):
            j = (i + 1) % segs
            o0i, o0j = add(p0, scale(ring[i], r_out)), add(p0, scale(ring[j], r_out))
            o1i, o1j = add(p1, scale(ring[i], r_out)), add(p1, scale(ring[j], r_out))
            i0i, i0j = add(p0, scale(ring[i], r_in)), add(p0, scale(ring[j], r_in))
            i1i, i1j = add(p1, scale(ring[i], r_in)), add(p1, scale(ring[j], r_in))
            ni, nj = ring[i], ring[j]
            self.face([(o0i, ni), (o0j, nj), (o1j, nj), (o1i, ni)])
            self.face([(i0j, scale(nj, -1)), (i0i, scale(ni, -1)), (i1i, scale(ni, -1)),
                       (i1j, scale(nj, -1))])
            back, front = scale(a, -1), a
            self.face([(o0j, back), (o0i, back), (i0i, back), (i0j, back)])
            self.face([(o1i, front), (o1j, front), (i1j, front), (i1i, front)])

    def sphere(self, c, r, segs=16, rings=8, axis=(1.0, 0.0, 0.0), hemisphere=False):
        """A UV sphere about `axis`; hemisphere=True keeps the half on the +axis side."""
        a, u, v = basis(axis)
        lat0 = 0.0 if hemisphere else -math.pi / 2

        def point(lat, lon):
            d = add(scale(a, math.sin(lat)),
                    scale(add(scale(u, math.cos(lon)), scale(v, math.sin(lon))), math.cos(lat)))
            return add(c, scale(d, r)), d

        for k in range(rings):
            la = lat0 + (math.pi / 2 - lat0) * k / rings
            lb = lat0 + (math.pi / 2 - lat0) * (k + 1) / rings
            for i in range(segs):
                lo0 = 2 * math.pi * i / segs
                lo1 = 2 * math.pi * (i + 1) / segs
                if k == rings - 1:
                    self.face([point(la, lo0), point(la, lo1), point(lb, lo0)])
                else:
                    self.face([point(la, lo0), point(la, lo1), point(lb, lo1), point(lb, lo0)])

    def box(self, c, half, axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))):
        """An oriented box: centre, half extents along the three (orthonormal) axes."""
        ex, ey, ez = (scale(axes[i], half[i]) for i in range(3))

        def corner(sx, sy, sz):
            return add(c, add(scale(ex, sx), add(scale(ey, sy), scale(ez, sz))))

        for n, e1, e2 in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            for s in (1, -1):
                ns = [0, 0, 0]
                ns[n] = s
                quad = []
                for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    k = [0, 0, 0]
                    k[n], k[e1], k[e2] = s, a * s, b
                    quad.append(corner(*k))
                self.face([(q, scale(axes[n], s)) for q in quad])

    def prism_y(self, profile_xz, y0, y1):
        """A convex x-z polygon, counter-clockwise with x to the right and z up, from y0 to y1."""
        n = len(profile_xz)
        near = [(x, y0, z) for x, z in profile_xz]
        far = [(x, y1, z) for x, z in profile_xz]
        self.face([(p, (0.0, -1.0, 0.0)) for p in near])
        self.face([(p, (0.0, 1.0, 0.0)) for p in reversed(far)])
        for i in range(n):
            j = (i + 1) % n
            edge = (profile_xz[j][0] - profile_xz[i][0], profile_xz[j][1] - profile_xz[i][1])
            # Outward normal of a counter-clockwise edge (dx, dz) is (dz, -dx).
            nrm = (edge[1], 0.0, -edge[0])
            self.face([(near[j], nrm), (near[i], nrm), (far[i], nrm), (far[j], nrm)])

    def write(self, obj_path, mtl_name):
        lines = ["# AUV render mesh written by scripts/make_auv_mesh.py; do not edit by hand.",
                 "# Body axes: x forward, y starboard, z down; metres; origin at the box centre.",
                 "mtllib " + mtl_name]
        # Corners are shared after rounding, which keeps the file small; the order of first use
        # fixes the numbering, so the output stays deterministic.
        v_index, vn_index, body = {}, {}, []
        for name, material, faces in self.groups:
            body += ["o " + name, "usemtl " + material]
            for f in faces:
                refs = []
                for vi, ni in f:
                    vs = "%.5f %.5f %.5f" % self.v[vi - 1]
                    ns = "%.4f %.4f %.4f" % self.vn[ni - 1]
                    refs.append("%d//%d" % (v_index.setdefault(vs, len(v_index) + 1),
                                            vn_index.setdefault(ns, len(vn_index) + 1)))
                for k in range(1, len(refs) - 1):  # fan split: every face here is convex
                    body.append("f %s %s %s" % (refs[0], refs[k], refs[k + 1]))
        lines += ["v " + s for s in v_index]
        lines += ["vn " + s for s in vn_index]
        lines += body
        with open(obj_path, "w", newline="\n") as out:
            out.write("\n".join(lines) + "\n")


def thruster(m, name, c, axis, r_out=0.048, length=0.07):
    """Ducted thruster centred at c, thrust along axis: duct, hub, three blades, two struts."""
    a, u, v = basis(axis)
    half = scale(a, length / 2)
    m.group(name + "_duct", "duct")
    m.duct(sub(c, half), add(c, half), r_out, r_out - 0.006)
    m.group(name + "_hub", "hub")
    m.cylinder(sub(c, scale(a, length * 0.45)), add(c, scale(a, length * 0.35)), 0.016, segs=12)
    m.sphere(add(c, scale(a, length * 0.35)), 0.016, segs=12, rings=4, axis=a, hemisphere=True)
    m.group(name + "_propeller", "propeller")
    r_in = r_out - 0.006
    for k in range(3):
        ang = 2 * math.pi * k / 3
        radial = add(scale(u, math.cos(ang)), scale(v, math.sin(ang)))
        tangential = cross(a, radial)
        # Pitched blades: the chord leans 30 degrees out of the disc, as a propeller's does.
        chord = unit(add(scale(tangential, math.cos(math.radians(30))),
                         scale(a, math.sin(math.radians(30)))))
        thick = cross(radial, chord)
        mid = add(c, scale(radial, (0.016 + r_in) / 2))
        m.box(mid, ((r_in - 0.016) / 2 - 0.002, 0.011, 0.0015), (radial, chord, thick))
    m.group(name + "_struts", "duct")
    for k in range(2):
        radial = scale(u, 1 if k == 0 else -1)
        mid = add(sub(c, scale(a, length * 0.38)), scale(radial, (0.016 + r_in) / 2))
        m.box(mid, ((r_in - 0.016) / 2 + 0.002, 0.003, 0.003), (radial, v if k == 0 else scale(v, -1), a))


def build():
    m = Mesh()
    L, W, H = SIZE_M
    r_rail = 0.011
    r_ball = 1.35 * r_rail
    # Rail centre lines stay a joint-ball radius inside the collision box; the bottom rails sit
    # on the skids.
    xf, xr = L / 2 - 0.03, -(L / 2 - 0.03)
    ys = W / 2 - r_ball - 0.001
    zt, zb = -(H / 2 - r_ball - 0.001), H / 2 - 0.0235 - r_rail

    # Cage: the 12 edges of a box of round rails, with a mid post on each side for the vertical
    # thrusters, and balls at the joints.
    m.group("frame", "frame")
    corners = [(x, y, z) for x in (xr, xf) for y in (-ys, ys) for z in (zt, zb)]
    edges = []
    for x in (xr, xf):
        for y in (-ys, ys):
            edges.append(((x, y, zt), (x, y, zb)))
        for z in (zt, zb):
            edges.append(((x, -ys, z), (x, ys, z)))
    for y in (-ys, ys):
        for z in (zt, zb):
            edges.append(((xr, y, z), (xf, y, z)))
        edges.append(((0.0, y, zt), (0.0, y, zb)))
    for p0, p1 in edges:
        m.cylinder(p0, p1, r_rail, segs=12, cap0=False, cap1=False)
    for c in corners:
        m.sphere(c, r_ball, segs=12, rings=6)

    # Skids under the bottom rails and black side plates carrying the vertical thrusters.
    m.group("skids", "skid")
    for y in (-ys, ys):
        m.box((0.0, y, H / 2 - 0.012), (L / 2 - 0.01, 0.012, 0.0115))
        m.prism_y([(-0.09, -0.11), (0.09, -0.11), (0.09, 0.14), (-0.09, 0.14)], y - 0.004,
                  y + 0.004)

    # Main hull along x, a little above the centre so the battery tube fits below.
    z_hull, r_hull = -0.035, 0.075
    x_hull0, x_hull1 = -0.215, 0.16
    m.group("hull", "hull")
    m.cylinder((x_hull0, 0.0, z_hull), (x_hull1, 0.0, z_hull), r_hull, segs=28, cap0=False,
               cap1=False)
    m.group("hull_endcap", "endcap")
    m.cylinder((x_hull0 - 0.02, 0.0, z_hull), (x_hull0, 0.0, z_hull), r_hull + 0.008, segs=28)
    for k in range(4):  # penetrators on the rear cap
        ang = 2 * math.pi * (k + 0.5) / 4
        c = (x_hull0 - 0.02, 0.035 * math.cos(ang), z_hull + 0.035 * math.sin(ang))
        m.cylinder(add(c, (-0.02, 0, 0)), c, 0.007, segs=8, cap1=False)
    # Front: orange flange ring and the camera dome, the feature that tells front from back.
    x_ring1 = x_hull1 + 0.025
    m.group("nose", "nose")
    m.cylinder((x_hull1, 0.0, z_hull), (x_ring1, 0.0, z_hull), r_hull + 0.01, segs=28)
    m.group("dome", "dome")
    m.sphere((x_ring1, 0.0, z_hull), r_hull - 0.006, segs=24, rings=8, hemisphere=True)
    m.group("camera", "camera")
    m.cylinder((x_ring1 - 0.005, 0.0, z_hull), (x_ring1 + 0.035, 0.0, z_hull), 0.022, segs=16)

    # Battery tube under the hull.
    m.group("battery", "battery")
    m.cylinder((-0.19, 0.0, 0.105), (0.13, 0.0, 0.105), 0.045, segs=20)
    m.group("battery_caps", "endcap")
    m.cylinder((0.13, 0.0, 0.105), (0.145, 0.0, 0.105), 0.05, segs=20)
    m.cylinder((-0.205, 0.0, 0.105), (-0.19, 0.0, 0.105), 0.05, segs=20)
    # Hull clamps from the battery tube up to the hull.
    m.group("clamps", "skid")
    for x in (-0.12, 0.08):
        m.box((x, 0.0, 0.035), (0.012, 0.03, 0.03))

    # Two buoyancy pontoons on top, each split around a vertical thruster; the front ends are
    # bevelled downwards like a real ROV's.
    z_f0, z_f1 = -(H / 2), -(H / 2) + 0.075
    m.group("foam", "foam")
    for y0, y1 in ((-ys + r_rail + 0.004, -0.085), (0.085, ys - r_rail - 0.004)):
        m.prism_y([(xr + 0.018, z_f0), (-0.06, z_f0), (-0.06, z_f1), (xr + 0.018, z_f1)], y0, y1)
        m.prism_y([(0.06, z_f0), (xf - 0.045, z_f0), (xf - 0.016, z_f0 + 0.035),
                   (xf - 0.016, z_f1), (0.06, z_f1)], y0, y1)

    # Four horizontal thrusters at the corners, vectored at 45 degrees (thrust axes in the x-y
    # plane, along the diagonals), and two vertical ones between the pontoon halves.
    z_h = 0.055
    for sx, sy, name in ((1, 1, "thruster_fs"), (1, -1, "thruster_fp"), (-1, 1, "thruster_rs"),
                         (-1, -1, "thruster_rp")):
        c = (sx * 0.175, sy * 0.13, z_h)
        thruster(m, name, c, unit((sx * 1.0, sy * 1.0, 0.0)))
    half_foam = (z_f1 - z_f0) / 2
    for sy, name in ((1, "thruster_vs"), (-1, "thruster_vp")):
        c = (0.0, sy * (0.085 + ys - r_rail - 0.004) / 2, z_f0 + half_foam)
        thruster(m, name, c, (0.0, 0.0, 1.0), r_out=0.046, length=z_f1 - z_f0)
    return m


def check_inside_box(m):
    for p in m.v:
        for k in range(3):
            if abs(p[k]) > SIZE_M[k] / 2 + 1e-9:
                raise SystemExit("vertex %r leaves the collision box along axis %d" % (p, k))


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "assets")
    m = build()
    check_inside_box(m)
    m.write(os.path.join(out_dir, "auv.obj"), "auv.mtl")
    with open(os.path.join(out_dir, "auv.mtl"), "w", newline="\n") as out:
        out.write("# Materials of auv.obj (scripts/make_auv_mesh.py); the renderer reads Kd.\n")
        for name, kd, what in MATERIALS:
            out.write("\n# %s\nnewmtl %s\nKd %.3f %.3f %.3f\n" % ((what, name) + kd))
    tris = sum(len(f) - 2 for _, _, faces in m.groups for f in faces)
    print("wrote %d vertices, %d triangles, %d groups" % (len(m.v), tris, len(m.groups)))


if __name__ == "__main__":
    main()
