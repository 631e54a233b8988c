#!/usr/bin/env python3
"""Whole-process import speed and peak memory: `lantern inspect FILE --json` against a program
that only parses the same file (`examples/tobj_parse.rs`, `examples/gltf_import.rs`), runs
alternated, medians of each. Generates the 1M-triangle torus OBJ (`tools/torus_obj.py`) into a
temporary folder. Build first: `cargo build --release --bin lantern --examples`.

    tools/import_speed.py [--runs 5] [--triangles 1000000] [MODEL ...]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from torus_obj import write_torus  # noqa: E402

RELEASE = os.path.join(ROOT, "target", "release")


def run(argv):
    """Wall seconds and peak resident MiB of one process."""
    # GNU time reports the peak of the program alone: a child forked from this script would
    # start with the script's own resident memory, which `ru_maxrss` keeps across `exec`.
    with tempfile.NamedTemporaryFile("r") as report:
        start = time.perf_counter()
        done = subprocess.run(
            ["/usr/bin/time", "-o", report.name, "-f", "%M", *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        wall = time.perf_counter() - start
        if done.returncode != 0:
            sys.exit(f"{' '.join(argv)} failed: {done.stderr.decode(errors='replace')}")
        return wall, int(report.read().split()[-1]) / 1024


def compare(model, runs):
    baseline = os.path.join(RELEASE, "examples", "tobj_parse" if model.endswith(".obj") else "gltf_import")
    commands = {"parse only": [baseline, model], "lantern": [os.path.join(RELEASE, "lantern"), "inspect", model, "--json"]}
    samples = {name: [] for name in commands}
    for _ in range(runs):
        for name, argv in commands.items():
            samples[name].append(run(argv))
    (base_t, base_m), (ours_t, ours_m) = (
        (statistics.median(s[0] for s in samples[n]), max(s[1] for s in samples[n])) for n in commands
    )
    print(
        f"| {os.path.basename(model)} | {base_t * 1000:.0f} ms | {ours_t * 1000:.0f} ms | {ours_t / base_t:.2f} "
        f"| {base_m:.0f} MiB | {ours_m:.0f} MiB | {ours_m / base_m:.2f} |"
    )


def main():
    parser = argparse.ArgumentParser()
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
            models = [
                torus,
                os.path.join(ROOT, "assets/models/obj/Teapot/teapot.obj"),
                os.path.join(ROOT, "assets/models/gltf/FlightHelmet/glTF/FlightHelmet.gltf"),
            ]
        print(f"{args.runs} alternated runs each; time: median, memory: peak resident")
        print()
        print("| file | parse only | lantern inspect --json | ratio | parse-only memory | lantern memory | ratio |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for model in models:
            compare(model, args.runs)


if __name__ == "__main__":
    main()
