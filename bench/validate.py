#!/usr/bin/env python3
"""Runs the paper's Table 2 models over several seeds and prints the comparison tables of
docs/validation.md (mean and spread beside the paper's values): Table 2 from each run's
report.json, Table 3 (thin sections at 50 % of x, y, z) from `settle3d analyze` of its pack.

    bench/validate.py [--seeds 1-5] [--models all|t|NAME,...] [--threads N] [--out DIR]

The runs are a sweep of the workflow (workflows/Snakefile, docs/sweeps.md): this script writes
the sweep file, lets Snakemake run what is missing (one job at a time with N threads), and
prints the tables from DIR/MODEL/seedS (default DIR build/validation), so an interrupted study
resumes where it stopped. Needs Debian's snakemake. ~6 min on 2 cores.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Paper Table 3: 3D, 2D mean, 2Dx, 2Dy, 2Dz [%], ratio 3D/2D.
PAPER_SECTIONS = {
    "quartz_medium_t": (77.7, 77.9, 78.4, 79.6, 75.6, 1.00),
    "quartz_medium_tr": (51.6, 49.6, 51.6, 49.8, 47.4, 1.04),
    "quartz_medium_trs": (50.1, 48.8, 47.6, 50.5, 48.3, 1.03),
    "quartz_fine_medium_t": (84.9, 86.7, 84.9, 89.5, 85.8, 0.98),
    "quartz_fine_medium_tr": (46.7, 44.8, 44.1, 46.2, 44.1, 1.04),
    "quartz_fine_medium_trs": (46.9, 43.7, 44.5, 47.3, 39.2, 1.07),
    "quartz_silt_fine_medium_tr": (43.5, 43.4, 42.6, 48.8, 38.7, 1.00),
    "quartz_feldspar_medium_tr": (59.8, 56.8, 50.8, 63.8, 55.8, 1.05),
    "quartz_feldspar_medium_trs": (55.7, 58.8, 57.5, 62.4, 56.4, 0.95),
    "quartz_feldspar_mica_medium_trs": (59.8, 62.1, 62.3, 66.4, 57.7, 0.96),
}

# Paper Table 2: G, V [mm3], Pt, Pe [%], S [mm2].
PAPER = {
    "quartz_medium_t": (195, 6.03, 77.67, 77.54, 85.53),
    "quartz_medium_tr": (396, 13.06, 51.62, 51.36, 182.62),
    "quartz_medium_trs": (375, 13.49, 50.05, 49.76, 184.44),
    "quartz_fine_medium_t": (1803, 4.09, 84.85, 84.67, 122.16),
    "quartz_fine_medium_tr": (3203, 14.40, 46.68, 46.23, 295.89),
    "quartz_fine_medium_trs": (2957, 14.35, 46.87, 46.42, 288.51),
    "quartz_silt_fine_medium_tr": (30992, 15.25, 43.53, 42.85, 451.52),
    "quartz_feldspar_medium_tr": (479, 10.87, 59.75, 59.47, 183.71),
    "quartz_feldspar_medium_trs": (561, 11.97, 55.65, 55.37, 201.15),
    "quartz_feldspar_mica_medium_trs": (739, 10.85, 59.80, 59.48, 223.28),
}


def seeds_of(text):
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def run_sweep(binary, models, seeds, threads, out_dir):
    """The runs as a sweep of the workflow (workflows/Snakefile): one job per model and seed, run
    one after another with `threads` each (so the times compare), finished runs kept."""
    snakemake = shutil.which("snakemake")
    if snakemake is None:
        sys.exit("validate.py: needs Snakemake for the runs (apt-get install snakemake; docs/sweeps.md)")
    os.makedirs(out_dir, exist_ok=True)
    sweep_file = os.path.join(out_dir, "validate_sweep.yaml")
    with open(sweep_file, "w") as f:
        f.write("# written by bench/validate.py\nruns:\n")
        for m in models:
            f.write(f"  - scene: scenes/{m}.toml\n    seeds: [{', '.join(str(s) for s in seeds)}]\n")
    cores = threads if threads > 0 else (os.cpu_count() or 1)
    cmd = [snakemake, "-s", os.path.join(ROOT, "workflows", "Snakefile"), "--configfile", sweep_file,
           "--config", f"out={os.path.abspath(out_dir)}", f"settle3d={os.path.abspath(binary)}", f"threads={cores}",
           "--cores", str(cores), "--directory", out_dir, "--quiet", "rules"]
    print("running:", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True)


def load(out_dir, model, seed):
    job = os.path.join(out_dir, model, f"seed{seed}")
    with open(os.path.join(job, "report.json")) as f:
        data = json.load(f)
    with open(os.path.join(job, "analysis", "analysis.json")) as f:
        data["analysis"] = json.load(f)
    return data


def stats(values):
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return mean, sd


def fmt(values, digits):
    mean, sd = stats(values)
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--models", default="all")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "validation"))
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "tools", "settle3d"))
    args = ap.parse_args()
    models = list(PAPER)
    if args.models == "t":
        models = [m for m in models if m.endswith("_t")]
    elif args.models != "all":
        models = args.models.split(",")
    seeds = seeds_of(args.seeds)
    os.makedirs(args.out, exist_ok=True)

    run_sweep(args.binary, models, seeds, args.threads, args.out)
    rows = [(m, [load(args.out, m, s) for s in seeds]) for m in models]

    n = len(seeds)
    print(f"Seeds {seeds[0]}-{seeds[-1]} ({n} runs per model); mean ± standard deviation.\n")
    print("| model | G in box (settled) | V [mm³] | Pt / Pe [%] | S [mm²] | paper G, V, Pt/Pe, S |")
    print("|---|---|---|---|---|---|")
    for m, reps in rows:
        g = [r["grains"] for r in reps]
        gs = [r["grains_settled"] for r in reps]
        v = [r["grain_volume_mm3"] for r in reps]
        pt = [100 * r["porosity_total"] for r in reps]
        pe = [100 * r["porosity_effective"] for r in reps]
        s = [r["inner_surface_mm2"] for r in reps]
        p = PAPER[m]
        print(f"| {m} | {fmt(g, 0)} ({fmt(gs, 0)}) | {fmt(v, 2)} | {fmt(pt, 2)} / {fmt(pe, 2)} | "
              f"{fmt(s, 1)} | {p[0]}, {p[1]:.2f}, {p[2]:.2f}/{p[3]:.2f}, {p[4]:.2f} |")
    print()
    print("| model | So: P75/P25 | So: √(Q3/Q1) | removed by sliding | jammed | forced stops | s per run |")
    print("|---|---|---|---|---|---|---|")
    for m, reps in rows:
        a = [r["trask_sorting"]["paper_P75_over_P25"] for r in reps]
        b = [r["trask_sorting"]["trask_sqrt_Q3_over_Q1"] for r in reps]
        sl = [r["removed_sliding"] for r in reps]
        jm = [r["removed_jammed"] for r in reps]
        fs = [r["forced_stops"] for r in reps]
        el = [r["elapsed_s"] for r in reps]
        print(f"| {m} | {fmt(a, 2)} | {fmt(b, 2)} | {fmt(sl, 0)} | {fmt(jm, 1)} | {sum(fs)} | {fmt(el, 1)} |")
    print()
    print("Table 3: thin sections at 50 % of each axis (exact section polygons).\n")
    print("| model | 3D | 2D mean | 2Dx | 2Dy | 2Dz | 3D/2D | paper 3D, 2D, x, y, z, ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for m, reps in rows:
        p3 = [100 * r["porosity_total"] for r in reps]
        p2 = [100 * r["analysis"]["porosity_2d_mean"] for r in reps]
        axes = {a: [100 * next(x["porosity_2d"] for x in r["analysis"]["sections"] if x["axis"] == a) for r in reps]
                for a in "xyz"}
        ratio = [a / b for a, b in zip(p3, p2)]
        p = PAPER_SECTIONS[m]
        print(f"| {m} | {fmt(p3, 1)} | {fmt(p2, 1)} | {fmt(axes['x'], 1)} | {fmt(axes['y'], 1)} | "
              f"{fmt(axes['z'], 1)} | {fmt(ratio, 2)} | {p[0]}, {p[1]}, {p[2]}, {p[3]}, {p[4]}, {p[5]:.2f} |")
    print()
    print("Bulk: porosity of the interior window (`settle3d analyze` default margin) and contacts.\n")
    print("| model | window porosity [%] | contacts per grain (window) | contacts per grain (all) |")
    print("|---|---|---|---|")
    for m, reps in rows:
        w = [100 * r["analysis"]["window"]["porosity"] for r in reps]
        cw = [r["analysis"]["window"]["contacts_per_grain"] for r in reps]
        ca = [r["analysis"]["contacts"]["per_grain_mean"] for r in reps]
        print(f"| {m} | {fmt(w, 1)} | {fmt(cw, 2)} | {fmt(ca, 2)} |")


if __name__ == "__main__":
    main()
