#!/usr/bin/env python3
"""Peak memory per input byte, for every kind of file Lantern reads: `lantern inspect FILE --json`
on generated files of each kind at two sizes, the peak resident memory of each run, and the
slope between them (MiB of memory per MiB of file) beside the peak per byte of the larger one.
The figures are in docs/robustness.md. Build first: `cargo build --release --bin lantern`.

    tools/memory_per_byte.py [--scale 1.0]
"""

import argparse
import os
import struct
import subprocess
import sys
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from torus_obj import write_torus  # noqa: E402

LANTERN = os.path.join(ROOT, "target", "release", "lantern")


def peak_mib(path):
    """Peak resident MiB of `lantern inspect PATH --json` (GNU time: the program alone)."""
    with tempfile.NamedTemporaryFile("r") as report:
        done = subprocess.run(
            ["/usr/bin/time", "-o", report.name, "-f", "%M", LANTERN, "inspect", path, "--json"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        if done.returncode != 0:
            sys.exit(f"inspect {path} failed: {done.stderr.decode(errors='replace')}")
        return int(report.read().split()[-1]) / 1024


def scene_of_cubes(path, n):
    with open(path, "w") as f:
        f.write('(format_version: 1, entities: [\n(id: 1, name: "Camera", camera: Some(Perspective(fov_y_deg: 45.0, near: 0.1))),\n')
        for i in range(n):
            f.write(
                f"(id: {i + 2}, translation: ({i % 1000}.0, 0.5, {i // 1000}.0), "
                "mesh: Some(Primitive(shape: Cube)), material: Some((diffuse: (0.5, 0.25, 0.125)))),\n"
            )
        f.write("])\n")


def scene_of_empties(path, n):
    with open(path, "w") as f:
        f.write("(format_version: 1, entities: [\n")
        f.write(",".join(f"(id:{i + 1})" for i in range(n)))
        f.write("])\n")


def obj_torus(path, n):
    with open(path, "w") as f:
        write_torus(f, n)


def mtl_library(path, n):
    base = os.path.splitext(path)[0]
    with open(base + ".mtl", "w") as f:
        for i in range(n):
            f.write(f"newmtl m{i}\nKd 0.5 0.25 0.125\nKs 0.1 0.1 0.1\nNs 20\n")
    with open(path, "w") as f:
        f.write(f"mtllib {os.path.basename(base)}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m0\nf 1 2 3\n")


def gltf_nodes(path, n):
    """A glTF of one triangle named by `n` nodes, the buffer beside it."""
    data = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    with open(os.path.splitext(path)[0] + ".bin", "wb") as f:
        f.write(data)
    nodes = ",".join(f'{{"mesh":0,"translation":[{i % 1000},0,{i // 1000}]}}' for i in range(n))
    with open(path, "w") as f:
        f.write(
            '{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"'
            + os.path.basename(os.path.splitext(path)[0])
            + '.bin"}],"bufferViews":[{"buffer":0,"byteLength":36}],'
            '"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],'
            '"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],'
            f'"nodes":[{nodes}],"scenes":[{{"nodes":[{",".join(str(i) for i in range(n))}]}}],"scene":0}}'
        )


def glb_mesh(path, n):
    """A GLB of one mesh of about `n` triangles (a strip of quads), positions and indices."""
    columns = max(1, n // 2)
    positions = b"".join(struct.pack("<3f", x, y, 0) for x in range(columns + 1) for y in (0, 1))
    indices = b"".join(
        struct.pack("<6I", 2 * q, 2 * q + 2, 2 * q + 1, 2 * q + 1, 2 * q + 2, 2 * q + 3) for q in range(columns)
    )
    binary = positions + indices
    vertices = 2 * (columns + 1)
    gltf = (
        '{"asset":{"version":"2.0"},"buffers":[{"byteLength":%d}],'
        '"bufferViews":[{"buffer":0,"byteLength":%d},{"buffer":0,"byteOffset":%d,"byteLength":%d}],'
        '"accessors":[{"bufferView":0,"componentType":5126,"count":%d,"type":"VEC3","min":[0,0,0],"max":[%d,1,0]},'
        '{"bufferView":1,"componentType":5125,"count":%d,"type":"SCALAR"}],'
        '"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],'
        '"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}'
        % (len(binary), len(positions), len(positions), len(indices), vertices, columns, 6 * columns)
    ).encode()
    gltf += b" " * (-len(gltf) % 4)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(gltf) + 8 + len(binary)))
        f.write(struct.pack("<II", len(gltf), 0x4E4F534A) + gltf)
        f.write(struct.pack("<II", len(binary), 0x004E4942) + binary)


def png_texture(path, side):
    """An OBJ with a texture of `side` x `side` noisy texels (PNG compresses them little)."""
    base = os.path.splitext(path)[0]
    rows = b"".join(b"\x00" + os.urandom(side * 3) for _ in range(side))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    with open(base + ".png", "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(rows, 1)) + chunk(b"IEND", b""))
    with open(base + ".mtl", "w") as f:
        f.write(f"newmtl t\nmap_Kd {os.path.basename(base)}.png\n")
    with open(path, "w") as f:
        f.write(f"mtllib {os.path.basename(base)}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n")
        f.write("usemtl t\nf 1/1 2/2 3/3\n")


def input_bytes(path):
    """Bytes of the file and of what it names beside it (same base name)."""
    folder, base = os.path.dirname(path), os.path.splitext(os.path.basename(path))[0]
    return sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder) if f.startswith(base + "."))


KINDS = [
    # name, file name, writer, small and large sizes
    ("scene file, cube entities", "s.lantern.ron", scene_of_cubes, 50_000, 250_000),
    ("scene file, empty entities", "e.lantern.ron", scene_of_empties, 200_000, 1_000_000),
    ("OBJ triangles", "t.obj", obj_torus, 200_000, 1_000_000),
    ("MTL materials", "m.obj", mtl_library, 12_000, 60_000),
    ("glTF nodes", "n.gltf", gltf_nodes, 20_000, 100_000),
    ("GLB triangles", "g.glb", glb_mesh, 400_000, 2_000_000),
    ("PNG texture (OBJ)", "p.obj", png_texture, 1024, 2896),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every size (0.1 for a quick look)")
    args = parser.parse_args()
    print("| input | small: MiB in, peak MiB | large: MiB in, peak MiB | slope (MiB per MiB) | peak per byte, large |")
    print("| --- | --- | --- | --- | --- |")
    for name, file_name, write, small, large in KINDS:
        figures = []
        for size in (small, large):
            with tempfile.TemporaryDirectory(prefix="lantern-memory-") as folder:
                path = os.path.join(folder, file_name)
                write(path, max(1, int(size * args.scale)))
                figures.append((input_bytes(path) / 2**20, peak_mib(path)))
        (in_a, peak_a), (in_b, peak_b) = figures
        slope = (peak_b - peak_a) / (in_b - in_a)
        print(
            f"| {name} | {in_a:.1f}, {peak_a:.0f} | {in_b:.1f}, {peak_b:.0f} | {slope:.1f} | {peak_b / in_b:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
