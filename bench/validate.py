#!/usr/bin/env python3
"""Runs the paper's Table 2 models over several seeds and prints the comparison tables of
docs/validation.md (mean and spread beside the paper's values).

    bench/validate.py [--seeds 1-5] [--models all|t|NAME,...] [--threads N] [--out DIR]

Reports are kept in DIR (default build/validation) and reused when present, so an interrupted
study resumes where it stopped. Long: the 0.02-0.63 mm model takes minutes per seed.
"""
import argparse
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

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


def run(binary, model, seed, threads, out_dir):
    out = os.path.join(out_dir, f"{model}_s{seed}")
    report = os.path.join(out, "report.json")
    if not os.path.exists(report):
        scene = os.path.join(ROOT, "scenes", model + ".toml")
        cmd = [binary, "run", scene, "-o", out, "--seed", str(seed), "--quiet"]
        if threads:
            cmd += ["--threads", str(threads)]
        print(f"running {model} seed {seed} ...", file=sys.stderr, flush=True)
        subprocess.run(cmd, check=True)
    with open(report) as f:
        return json.load(f)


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

    rows = []
    for m in models:
        reps = [run(args.binary, m, s, args.threads, args.out) for s in seeds]
        rows.append((m, reps))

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


if __name__ == "__main__":
    main()
