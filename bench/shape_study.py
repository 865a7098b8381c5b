#!/usr/bin/python3
"""Packs of one grain shape each, beside published random packings (docs/validation.md,
"Packs of other shapes").

    bench/shape_study.py --settle3d build/tools/settle3d [--seeds 1 2 3] [--box 3.0]

For each shape: one size (0.3 mm sieve diameter, like the sphere check), translation and
rotation, periodic sides, a cubic box (3 mm: 10 sieve diameters), seeds 1-3. Reports, mean ± sd
over the seeds: grains in the box, porosity and contacts per grain in the interior window
(`settle3d analyze`'s default margin), jammed grains, forced stops and the run's time. Prints a
Markdown table. About 10 minutes on the 2-core development machine (595 s of `run` on 2026-12-18).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHAPES_DIR = os.path.join(ROOT, "scenes", "shapes")

# name: (grain table keys, what it stands for)
SHAPES = {
    "sphere (icosphere, level 3)": ('type = "quartz"\naxis_ratios = [1.0, 1.0, 1.0]\nrefinement = 3', "reference"),
    "ellipsoid 1.25 : 1 : 0.8": ('type = "quartz"\nshape = "ellipsoid"\naxis_ratios = [1.25, 1.0, 0.8]\nrefinement = 3', ""),
    "oblate ellipsoid 1 : 1 : 0.5": ('type = "quartz"\nshape = "ellipsoid"\naxis_ratios = [1.0, 1.0, 0.5]\nrefinement = 3', ""),
    "superellipsoid cube, p = 8": ('type = "quartz"\nshape = "superellipsoid"\naxis_ratios = [1.0, 1.0, 1.0]\nblockiness = 8\nrefinement = 3', ""),
    "cube (file)": ('type = "quartz"\nshape = "%s"' % os.path.join(SHAPES_DIR, "cube.obj"), ""),
    "tetrahedron (file)": ('type = "quartz"\nshape = "%s"' % os.path.join(SHAPES_DIR, "tetrahedron.obj"), ""),
    "cylinder 1.4 : 1 (file)": ('type = "quartz"\nshape = "%s"' % os.path.join(SHAPES_DIR, "cylinder.obj"), ""),
    "plate 1 : 1 : 0.3, p = 4": ('type = "quartz"\nshape = "superellipsoid"\naxis_ratios = [1.0, 1.0, 0.3]\nblockiness = 4\nrefinement = 3', ""),
    "sand grain s = 0.7, roundness 0.3": ('type = "quartz"\nshape = "sand_grain"\nsphericity = 0.7\nroundness = 0.3\nvariants = 16\nrefinement = 2', ""),
}


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("failed: " + " ".join(cmd) + "\n" + r.stderr)
    return r


def mean_sd(xs, fmt):
    if len(xs) == 1:
        return fmt % xs[0]
    return (fmt + " ± " + fmt) % (statistics.mean(xs), statistics.stdev(xs))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--settle3d", required=True)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--box", type=float, default=3.0)
    args = p.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for name, (keys, _) in SHAPES.items():
            res = {"in_box": [], "porosity": [], "contacts": [], "jammed": [], "forced": [], "time": []}
            for seed in args.seeds:
                scene = os.path.join(work, "scene.toml")
                with open(scene, "w") as f:
                    f.write("[box]\nsize = [%g, %g, %g]\n[run]\nseed = %d\nprocesses = [\"translation\", \"rotation\"]\n"
                            "[boundaries]\nsides = \"periodic\"\n[[grain]]\n%s\n"
                            "fractions = [{ min = 0.3, max = 0.3, mass_percent = 100.0 }]\n"
                            % (args.box, args.box, args.box, seed, keys))
                out = os.path.join(work, "out")
                t0 = time.monotonic()
                run([args.settle3d, "run", scene, "-o", out, "--quiet"])
                res["time"].append(time.monotonic() - t0)
                run([args.settle3d, "analyze", os.path.join(out, "pack.s3d"), "-o", os.path.join(work, "an"), "--quiet"])
                with open(os.path.join(work, "an", "analysis.json")) as f:
                    a = json.load(f)
                res["in_box"].append(a["grains"])
                res["porosity"].append(100.0 * a["window"]["porosity"])
                res["contacts"].append(a["window"]["contacts_per_grain"])
                res["jammed"].append(a["removed_jammed"])
                res["forced"].append(a["forced_stops"])
                print(f"{name}, seed {seed}: {a['grains']} grains, window porosity {res['porosity'][-1]:.2f} %, "
                      f"{res['contacts'][-1]:.2f} contacts, {res['time'][-1]:.1f} s", file=sys.stderr, flush=True)
            rows.append((name, res))
    print(f"| shape | grains in box | window porosity [%] | packing fraction | contacts per grain (window) | jammed | forced stops | time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for name, r in rows:
        phi = [1.0 - x / 100.0 for x in r["porosity"]]
        print(f"| {name} | {mean_sd(r['in_box'], '%.0f')} | {mean_sd(r['porosity'], '%.2f')} | {mean_sd(phi, '%.3f')} | "
              f"{mean_sd(r['contacts'], '%.2f')} | {sum(r['jammed'])} | {sum(r['forced'])} | {statistics.median(r['time']):.1f} |")


if __name__ == "__main__":
    main()
