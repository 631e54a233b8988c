#!/usr/bin/env python3
"""Writes a torus OBJ of about N triangles (default 1,000,000), one mesh, no normals, to stdout
or a file: the input of `tools/import_speed.py`. Not committed output: generate it."""

import math
import sys


def write_torus(out, triangles=1_000_000, major=1.0, minor=0.35):
    # rings * sides quads, two triangles each.
    sides = max(3, int(math.sqrt(triangles / 2 / 2)))
    rings = max(3, triangles // (2 * sides))
    lines = []
    for i in range(rings):
        u = 2 * math.pi * i / rings
        for j in range(sides):
            v = 2 * math.pi * j / sides
            r = major + minor * math.cos(v)
            lines.append(f"v {r * math.cos(u):.6f} {minor * math.sin(v):.6f} {r * math.sin(u):.6f}\n")
    out.write("o torus\n")
    out.writelines(lines)
    lines = []
    for i in range(rings):
        i1 = (i + 1) % rings
        for j in range(sides):
            j1 = (j + 1) % sides
            a, b, c, d = (1 + i * sides + j, 1 + i1 * sides + j, 1 + i1 * sides + j1, 1 + i * sides + j1)
            lines.append(f"f {a} {d} {c}\nf {a} {c} {b}\n")
    out.writelines(lines)
    return 2 * rings * sides


def main(argv):
    import argparse

    parser = argparse.ArgumentParser(
        description="Write a torus OBJ of about TRIANGLES triangles (one mesh, no normals): "
        "the input of tools/import_speed.py and of the editor's big-model checks."
    )
    parser.add_argument("output", nargs="?", help="the OBJ file to write (default: standard output)")
    parser.add_argument("triangles", nargs="?", type=int, default=1_000_000, help="about how many triangles")
    args = parser.parse_args(argv)
    if args.triangles < 18:
        parser.error(f"triangles is {args.triangles}; expected at least 18 (3 rings of 3 sides)")
    if args.output is None:
        count = write_torus(sys.stdout, args.triangles)
    else:
        with open(args.output, "w") as f:
            count = write_torus(f, args.triangles)
    print(f"{count} triangles", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
