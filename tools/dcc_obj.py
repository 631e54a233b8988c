#!/usr/bin/env python3
"""Writes OBJ files shaped as modelling tools export them (quads and n-gons, `v/vt/vn` corners,
several objects, materials, smoothing groups): a torus surface of about N triangles, the input of
`tools/import_speed.py --kinds` and of the tests that compare the import's mesh paths. Not
committed output: generate it.

    tools/dcc_obj.py --kind quads-vt-vn OUT.obj [--triangles 1000000]
    tools/dcc_obj.py --faces ngons --corners v/vt --objects 2 OUT.obj
"""

import argparse
import math
import os
import sys

# The kinds of file issue 32 measures, as options of this tool.
KINDS = {
    # Blender's default export of a flat-shaded mesh: quads, texture coordinates and one normal per
    # face, several objects.
    "quads-vt-vn": dict(faces="quads", corners="v/vt/vn", objects=4, materials=1, smoothing=0, normals="flat"),
    # The same smooth-shaded: one normal per position.
    "quads-vt-vn-smooth": dict(faces="quads", corners="v/vt/vn", objects=4, materials=1, smoothing=0),
    "quads-vn": dict(faces="quads", corners="v//vn", objects=1, materials=1, smoothing=0),
    "ngons-vt": dict(faces="ngons", corners="v/vt", objects=1, materials=1, smoothing=0),
    "triangles-materials": dict(faces="triangles", corners="v/vt/vn", objects=2, materials=4, smoothing=0),
    "smoothing-groups": dict(faces="quads", corners="v", objects=1, materials=1, smoothing=4),
}

CORNERS = ("v", "v/vt", "v//vn", "v/vt/vn")


def torus_point(u, v, major=1.0, minor=0.35):
    r = major + minor * math.cos(v)
    return (r * math.cos(u), minor * math.sin(v), r * math.sin(u))


def torus_normal(u, v):
    return (math.cos(v) * math.cos(u), math.sin(v), math.cos(v) * math.sin(u))


def grid_size(triangles, faces):
    """Rings and sides of the torus grid whose faces give about `triangles` triangles."""
    quads = triangles / 2
    sides = max(8, int(math.sqrt(quads / 2)))
    rings = max(4, int(quads // sides))
    return rings, sides


def ngon_runs(sides, strip):
    """The n-gons of one strip of quads: (first side, quads spanned, whether one top corner is
    left out), 5 to 12 corners each, covering the strip's `sides` quads."""
    runs = []
    j = 0
    k = strip
    while j < sides:
        span = 2 + k % 4  # 2 to 5 quads: 6 to 12 corners, or 5 to 11 with a top corner left out
        skip = (k // 4) % 2 == 1
        if j + span > sides:
            span = sides - j
            if span < 2:
                # One quad left: the last run takes it, or gives it one quad to make two.
                first, last_span, last_skip = runs.pop()
                if last_span < 5:
                    runs.append((first, last_span + 1, last_skip))
                else:
                    runs.extend([(first, last_span - 1, last_skip), (j - 1, 2, False)])
                break
            skip = False
        runs.append((j, span, skip))
        j += span
        k += 1
    return runs


def write_obj(out, triangles, faces, corners, objects, materials, smoothing, normals="smooth", mtl_name=None):
    """Writes the file; returns the triangles its faces make."""
    rings, sides = grid_size(triangles, faces)
    objects = max(1, min(objects, rings))
    has_vt = "vt" in corners
    has_vn = corners.endswith("vn")
    written = 0
    if materials > 1 and mtl_name:
        out.write(f"mtllib {mtl_name}\n")
    base_v = base_vt = base_vn = 0
    for o in range(objects):
        first_ring, end_ring = o * rings // objects, (o + 1) * rings // objects
        rows = end_ring - first_ring + 1
        # One object is the closed torus: its last ring of faces ends at its first ring of
        # positions. Several objects each have their own boundary rings, as separate meshes do.
        position_rows = rings if objects == 1 else rows

        # The object's statements and faces (as grid points: row of this object, side), in order.
        items = []
        strips = rows - 1
        material = -1
        group = None
        for i in range(strips):
            if materials > 1:
                m = i * materials // strips
                if m != material:
                    material = m
                    items.append(f"usemtl material{m}\n")
            if smoothing > 0:
                # Bands of strips cycle through groups 1..N and `s off`.
                band = (first_ring + i) * (smoothing + 1) * 4 // rings % (smoothing + 1)
                g = "off" if band == smoothing else str(band + 1)
                if g != group:
                    group = g
                    items.append(f"s {g}\n")
            if faces == "ngons":
                for j, span, skip in ngon_runs(sides, first_ring + i):
                    bottom = [(i, j + s) for s in range(span + 1)]
                    top = [(i + 1, j + s) for s in range(span, -1, -1)]
                    if skip:
                        del top[span // 2]
                    items.append(bottom + top)
                continue
            for j in range(sides):
                a, b, c, d = (i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)
                if faces == "quads":
                    items.append([a, b, c, d])
                else:
                    items.extend([[a, b, c], [a, c, d]])

        def angles(i, j):
            return 2 * math.pi * (first_ring + i) / rings, 2 * math.pi * j / sides

        out.write(f"o part{o}\n")
        lines = []
        for i in range(position_rows):
            for j in range(sides):
                x, y, z = torus_point(*angles(i, j))
                lines.append(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        if has_vt:
            # One more column than positions: the seam where the texture wraps.
            for i in range(rows):
                for j in range(sides + 1):
                    lines.append(f"vt {j / sides:.6f} {(first_ring + i) / rings:.6f}\n")
        normal_count = 0
        if has_vn and normals == "smooth":
            for i in range(position_rows):
                for j in range(sides):
                    x, y, z = torus_normal(*angles(i, j))
                    lines.append(f"vn {x:.4f} {y:.4f} {z:.4f}\n")
            normal_count = position_rows * sides
        elif has_vn:
            # Flat shading, as Blender writes it: one normal per face, at its centre.
            for item in items:
                if isinstance(item, list):
                    i = sum(p[0] for p in item) / len(item)
                    j = sum(p[1] for p in item) / len(item)
                    x, y, z = torus_normal(*angles(i, j))
                    lines.append(f"vn {x:.4f} {y:.4f} {z:.4f}\n")
                    normal_count += 1
        out.writelines(lines)

        def corner(i, j, face):
            """Grid point (row i of this object, side j, j == sides is the seam) of face number
            `face` of the object as a corner."""
            v = base_v + 1 + i % position_rows * sides + j % sides
            vt = base_vt + 1 + i * (sides + 1) + j
            vn = base_vn + 1 + (face if normals == "flat" else v - base_v - 1)
            if corners == "v":
                return f"{v}"
            if corners == "v/vt":
                return f"{v}/{vt}"
            if corners == "v//vn":
                return f"{v}//{vn}"
            return f"{v}/{vt}/{vn}"

        lines = []
        face = 0
        for item in items:
            if isinstance(item, str):
                lines.append(item)
                continue
            lines.append("f " + " ".join(corner(i, j, face) for i, j in item) + "\n")
            written += len(item) - 2
            face += 1
        out.writelines(lines)
        base_v += position_rows * sides
        base_vt += rows * (sides + 1) if has_vt else 0
        base_vn += normal_count
    return written


def write_mtl(path, materials):
    with open(path, "w") as f:
        for m in range(materials):
            t = m / max(1, materials - 1)
            f.write(f"newmtl material{m}\nKa 0.1 0.1 0.1\nKd {0.2 + 0.6 * t:.3f} 0.5 {0.8 - 0.6 * t:.3f}\n")
            f.write("Ks 0.2 0.2 0.2\nNs 32\n\n")


def write_kind(path, triangles, faces, corners, objects, materials, smoothing, normals="smooth"):
    """Writes the OBJ file at `path` (and its MTL beside it where it has materials); returns
    the triangles."""
    mtl_name = None
    if materials > 1:
        mtl_name = os.path.splitext(os.path.basename(path))[0] + ".mtl"
        write_mtl(os.path.join(os.path.dirname(path) or ".", mtl_name), materials)
    with open(path, "w") as f:
        return write_obj(f, triangles, faces, corners, objects, materials, smoothing, normals, mtl_name)


def main(argv):
    parser = argparse.ArgumentParser(
        description="Write an OBJ file shaped as modelling tools export them: a torus surface of about "
        "TRIANGLES triangles in quads, n-gons (5 to 12 corners) or triangles, with the corners, objects, "
        "materials and smoothing groups asked for. A --kind sets all of these at once; options after it "
        "change them.",
        epilog="kinds: "
        + "; ".join(f"{name} ({', '.join(f'{k} {v}' for k, v in kind.items())})" for name, kind in KINDS.items()),
    )
    parser.add_argument("output", help="the OBJ file to write (an MTL file is written beside it with --materials > 1)")
    parser.add_argument("--kind", choices=sorted(KINDS), help="a preset of the options below")
    parser.add_argument("--triangles", type=int, default=1_000_000, help="about how many triangles (default 1000000)")
    parser.add_argument("--faces", choices=("triangles", "quads", "ngons"))
    parser.add_argument("--corners", choices=CORNERS, help="what each face corner refers to")
    parser.add_argument("--objects", type=int, help="objects (`o`), each its own vertices")
    parser.add_argument("--materials", type=int, help="materials per object (`usemtl`), in runs of faces")
    parser.add_argument("--smoothing", type=int, help="smoothing groups (`s 1` to `s N`, and `s off`); 0: none")
    parser.add_argument(
        "--normals",
        choices=("smooth", "flat"),
        help="with `vn` corners: one normal per position (smooth shading) or per face (flat shading)",
    )
    args = parser.parse_args(argv)
    options = dict(faces="quads", corners="v", objects=1, materials=1, smoothing=0, normals="smooth")
    if args.kind:
        options.update(KINDS[args.kind])
    for name in options:
        if getattr(args, name) is not None:
            options[name] = getattr(args, name)
    if args.triangles < 64:
        parser.error(f"--triangles is {args.triangles}; expected at least 64")
    for name in ("objects", "materials"):
        if options[name] < 1:
            parser.error(f"--{name} is {options[name]}; expected at least 1")
    if options["smoothing"] < 0:
        parser.error(f"--smoothing is {options['smoothing']}; expected 0 or more")
    count = write_kind(args.output, args.triangles, **options)
    print(f"{count} triangles, {os.path.getsize(args.output) / 1e6:.1f} MB", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
