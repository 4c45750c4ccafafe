#!/usr/bin/env python3
"""Writes the OBJ meshes of simgrasp's scene library (scenes/meshes/*.obj), deterministically.

Each object is a closed surface of revolution about its Z axis (a profile in (r, z) turned through
a full circle), plus, for the mug, a handle swept along a half circle. Units: metres; Z up; the
origin on the axis at the object's base. Run: python3 scripts/make_meshes.py (no dependencies).
"""
import math
import os

SEGMENTS = 32


def revolve(profile, segments=SEGMENTS):
    """A closed surface from a closed profile [(r, z), ...] listed counter-clockwise in (r, z)."""
    verts, faces = [], []
    ring = []
    for r, z in profile:
        if r == 0.0:
            ring.append([len(verts)])
            verts.append((0.0, 0.0, z))
        else:
            idx = []
            for k in range(segments):
                a = 2.0 * math.pi * k / segments
                idx.append(len(verts))
                verts.append((r * math.cos(a), r * math.sin(a), z))
            ring.append(idx)
    n = len(profile)
    for i in range(n):
        a, b = ring[i], ring[(i + 1) % n]
        for k in range(segments):
            k1 = (k + 1) % segments
            if len(a) == 1 and len(b) == 1:
                continue
            if len(a) == 1:
                faces.append((a[0], b[k], b[k1]))
            elif len(b) == 1:
                faces.append((a[k], b[0], a[k1]))
            else:
                faces.append((a[k], b[k], b[k1]))
                faces.append((a[k], b[k1], a[k1]))
    return verts, faces


def sweep_tube(centre, major, minor, a0, a1, steps=16, sides=12):
    """A closed tube of radius `minor` along an arc of radius `major` in the XZ plane around `centre`."""
    verts, faces = [], []
    rings = []
    for i in range(steps + 1):
        t = a0 + (a1 - a0) * i / steps
        cx = centre[0] + major * math.cos(t)
        cz = centre[2] + major * math.sin(t)
        nx, nz = math.cos(t), math.sin(t)
        idx = []
        for k in range(sides):
            b = 2.0 * math.pi * k / sides
            # Circle in the plane spanned by the arc normal (nx, 0, nz) and Y.
            dx, dy, dz = nx * math.cos(b), math.sin(b), nz * math.cos(b)
            idx.append(len(verts))
            verts.append((cx + minor * dx, centre[1] + minor * dy, cz + minor * dz))
        rings.append(idx)
    for i in range(steps):
        for k in range(sides):
            k1 = (k + 1) % sides
            a, b = rings[i], rings[i + 1]
            faces.append((a[k], b[k], b[k1]))
            faces.append((a[k], b[k1], a[k1]))
    for ring, flip in ((rings[0], True), (rings[-1], False)):
        c = len(verts)
        verts.append(tuple(sum(verts[j][d] for j in ring) / len(ring) for d in range(3)))
        for k in range(sides):
            f = (c, ring[k], ring[(k + 1) % sides])
            faces.append(f[::-1] if flip else f)
    return verts, faces


def merge(*parts):
    verts, faces = [], []
    for v, f in parts:
        base = len(verts)
        verts.extend(v)
        faces.extend(tuple(base + i for i in tri) for tri in f)
    return verts, faces


def write_obj(path, mesh, comment):
    verts, faces = mesh
    with open(path, "w") as out:
        out.write(f"# {comment}\n# written by scripts/make_meshes.py\n")
        for v in verts:
            out.write("v %.6f %.6f %.6f\n" % v)
        for f in faces:
            out.write("f %d %d %d\n" % (f[0] + 1, f[1] + 1, f[2] + 1))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = os.path.join(here, "..", "scenes", "meshes")
    os.makedirs(out, exist_ok=True)
    # Mug: 80 mm across, 95 mm tall, 5 mm wall, 8 mm base; a handle on +X.
    body = revolve([(0.0, 0.0), (0.040, 0.0), (0.040, 0.095), (0.035, 0.095), (0.035, 0.008), (0.0, 0.008)])
    handle = sweep_tube((0.040, 0.0, 0.050), 0.028, 0.006, -math.radians(75), math.radians(75))
    write_obj(os.path.join(out, "mug.obj"), merge(body, handle), "mug: 80 mm diameter, 95 mm tall, handle on +X")
    # Bowl: 160 mm across the rim, 60 mm deep, 6 mm wall, 70 mm flat foot.
    outer = [(0.0, 0.0), (0.035, 0.0)]
    inner = []
    for i in range(1, 9):
        a = math.radians(90.0 * i / 8)
        outer.append((0.035 + 0.045 * math.sin(a), 0.060 * (1 - math.cos(a))))
    for i in range(8, 0, -1):
        a = math.radians(90.0 * i / 8)
        inner.append((0.035 + 0.039 * math.sin(a), 0.006 + 0.054 * (1 - math.cos(a))))
    write_obj(os.path.join(out, "bowl.obj"), revolve(outer + inner + [(0.0, 0.006)]), "bowl: 160 mm rim, 60 mm deep")
    # Tape roll: 100 mm across, on a 76 mm (3 inch) core, 25 mm wide (a torus-like ring).
    write_obj(os.path.join(out, "tape_roll.obj"), revolve([(0.038, 0.0), (0.050, 0.0), (0.050, 0.025), (0.038, 0.025)], 48),
              "tape roll: 100 mm outer, 76 mm inner, 25 mm wide")
    # Screwdriver: a hexagonal handle 28 mm across the corners and 100 mm long (so it does not roll),
    # a hexagonal 6 mm shaft 100 mm long, along +Z.
    write_obj(os.path.join(out, "screwdriver.obj"),
              revolve([(0.0, 0.0), (0.014, 0.0), (0.014, 0.100), (0.003, 0.100), (0.003, 0.200), (0.0, 0.200)], 6),
              "screwdriver: hexagonal handle 28 x 100 mm, shaft 6 x 100 mm, along +Z")


if __name__ == "__main__":
    main()
