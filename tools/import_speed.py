#!/usr/bin/env python3
"""Whole-process import speed and peak memory: `lantern inspect FILE --json` against a program
that only parses the same file (`examples/tobj_parse.rs`, `examples/gltf_import.rs`), runs
alternated, medians of each. Generates the 1M-triangle torus OBJ (`tools/torus_obj.py`) into a
temporary folder, or with `--kinds` the files `tools/dcc_obj.py` writes (quads, n-gons, materials,
smoothing groups). `--other` alternates an older `lantern` build with the two. `--busy-core`
keeps one core busy (a loop pinned to the last core by `taskset`)
while it measures. Each row ends with the load average (1 minute) after its runs. Build first:
`cargo build --release --bin lantern --examples`.

    tools/import_speed.py [--runs 5] [--triangles 1000000] [--kinds [KIND ...]] [--busy-core]
                          [--other OLD_LANTERN] [MODEL ...]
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
from dcc_obj import KINDS, write_kind  # noqa: E402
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


def compare(model, runs, other=None):
    baseline = os.path.join(RELEASE, "examples", "tobj_parse" if model.endswith(".obj") else "gltf_import")
    commands = {"parse only": [baseline, model], "lantern": [os.path.join(RELEASE, "lantern"), "inspect", model, "--json"]}
    if other:
        commands["other"] = [other, "inspect", model, "--json"]
    samples = {name: [] for name in commands}
    for _ in range(runs):
        for name, argv in commands.items():
            samples[name].append(run(argv))
    medians = {n: (statistics.median(s[0] for s in samples[n]), max(s[1] for s in samples[n])) for n in commands}
    (base_t, base_m), (ours_t, ours_m) = medians["parse only"], medians["lantern"]
    load = open("/proc/loadavg").read().split()[0]
    row = (
        f"| {os.path.basename(model)} | {base_t * 1000:.0f} ms | {ours_t * 1000:.0f} ms | {ours_t / base_t:.2f} "
        f"| {base_m:.0f} MiB | {ours_m:.0f} MiB | {ours_m / base_m:.2f} |"
    )
    if other:
        other_t, other_m = medians["other"]
        row += f" {other_t * 1000:.0f} ms | {other_t / base_t:.2f} | {other_m:.0f} MiB | {other_m / base_m:.2f} |"
    print(f"{row} {load} |", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="alternated runs of each program per file")
    parser.add_argument("--triangles", type=int, default=1_000_000, help="about how many triangles generated files have")
    parser.add_argument(
        "--kinds",
        nargs="*",
        choices=sorted(KINDS),
        help="measure the files tools/dcc_obj.py writes of these kinds (all, when none is named)",
    )
    parser.add_argument("--busy-core", action="store_true", help="keep one core busy while measuring")
    parser.add_argument(
        "--other", metavar="LANTERN", help="another lantern binary (an older build) to alternate with the two"
    )
    parser.add_argument("models", nargs="*")
    args = parser.parse_args()
    busy = None
    if args.busy_core:
        last_core = str(os.cpu_count() - 1)
        busy = subprocess.Popen(["taskset", "-c", last_core, "sh", "-c", "while :; do :; done"])
    try:
        measure(args)
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()


def measure(args):
    with tempfile.TemporaryDirectory() as tmp:
        models = list(args.models)
        if args.kinds is not None:
            for kind in args.kinds or sorted(KINDS):
                path = os.path.join(tmp, f"{kind}.obj")
                count = write_kind(path, args.triangles, **KINDS[kind])
                print(f"{kind}.obj: {count} triangles, {os.path.getsize(path) / 1e6:.1f} MB", file=sys.stderr)
                models.append(path)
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
        busy = ", one core kept busy" if args.busy_core else ""
        print(f"{args.runs} alternated runs each{busy}; time: median, memory: peak resident")
        print()
        other = " other | ratio | other memory | ratio |" if args.other else ""
        print(
            "| file | parse only | lantern inspect --json | ratio | parse-only memory | lantern memory | ratio "
            f"|{other} load |"
        )
        print("| --- " + "| ---: " * (11 if args.other else 7) + "|")
        for model in models:
            compare(model, args.runs, args.other)


if __name__ == "__main__":
    main()
