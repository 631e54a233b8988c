#!/usr/bin/env python3
"""Whole-process export speed and peak memory: `lantern export SCENE -o OUT.glb` against
`lantern import MODEL` of the scene's model, runs alternated, medians of each. An export loads
the scene (importing its model) before it writes, so the ratio shows what writing the file adds.
Also the export's peak against the bytes of vertex and index data it writes. Generates the
1M-triangle torus OBJ (`tools/torus_obj.py`) into a temporary folder. Build first:
`cargo build --release --bin lantern`.

    tools/export_speed.py [--runs 5] [--triangles 1000000] [MODEL ...]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from import_speed import run  # noqa: E402
from torus_obj import write_torus  # noqa: E402

LANTERN = os.path.join(ROOT, "target", "release", "lantern")


def compare(model, runs, tmp):
    name = os.path.splitext(os.path.basename(model))[0]
    if not os.path.abspath(model).startswith(tmp):
        # The scene sits beside the model, as `lantern import` writes it: a copy of the model's
        # folder, so the repository gets no files.
        copy = os.path.join(tmp, name)
        shutil.copytree(os.path.dirname(model), copy)
        model = os.path.join(copy, os.path.basename(model))
    scene = os.path.join(os.path.dirname(model), f"{name}.lantern.ron")
    out = os.path.join(tmp, f"{name}.glb")
    commands = {
        "import": [LANTERN, "import", model, "-o", scene, "--force"],
        "export": [LANTERN, "export", scene, "-o", out, "--force"],
    }
    subprocess.run(commands["import"], check=True, stdout=subprocess.DEVNULL)
    samples = {name: [] for name in commands}
    for _ in range(runs):
        for key, argv in commands.items():
            samples[key].append(run(argv))
    report = subprocess.run([*commands["export"], "--json"], check=True, capture_output=True)
    geometry_mib = json.loads(report.stdout)["summary"]["geometry_bytes"] / 2**20
    (import_t, import_m), (export_t, export_m) = (
        (statistics.median(s[0] for s in samples[n]), max(s[1] for s in samples[n])) for n in commands
    )
    print(
        f"| {os.path.basename(model)} | {import_t * 1000:.0f} ms | {export_t * 1000:.0f} ms | {export_t / import_t:.2f} "
        f"| {import_m:.0f} MiB | {export_m:.0f} MiB | {geometry_mib:.1f} MiB | {(export_m - import_m) / max(geometry_mib, 1e-9):.2f} |"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("models", nargs="*")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        models = args.models
        if not models:
            torus = os.path.join(tmp, "torus.obj")
            with open(torus, "w") as f:
                count = write_torus(f, args.triangles)
            print(f"torus.obj: {count} triangles, {os.path.getsize(torus) / 1e6:.1f} MB", file=sys.stderr)
            models = [torus, os.path.join(ROOT, "assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf")]
        print(f"{args.runs} alternated runs each; time: median, memory: peak resident")
        print()
        print(
            "| model | lantern import | lantern export | ratio | import memory | export memory "
            "| geometry written | export's extra memory / geometry |"
        )
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for model in models:
            compare(model, args.runs, tmp)


if __name__ == "__main__":
    main()
