#!/usr/bin/python3
"""What accuracy costs (docs/accuracy.md): quartz medium sand tr at refinement levels 0-5 over
seeds 1-5, in one sitting. For each level: triangles per grain, volume and area of the refined
icosahedron as % of the sphere (paper Table 1), time per settled grain, grains/s, porosity (whole
box and bulk window) mean and sd over the seeds, contacts per grain in the bulk window, jammed
grains and forced stops; then the kernel variants at levels 1 and 2 (same pack, other speed).

    bench/accuracy_study.py [--levels 0-5] [--seeds 1-5] [--threads 2] [--out DIR]
                            [--binary build/tools/settle3d] [--plot docs/images/accuracy_refinement.png]

Prints the markdown tables; writes DIR/accuracy.csv and the plot (porosity and time against the
level). Runs are kept in DIR (default build/accuracy) and reused, so an interrupted study resumes.
Uses Debian's python3 with python3-matplotlib for the plot.
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "quartz_medium_tr.toml")


def span(text):
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def icosphere_fractions(level):
    """Volume and area of the level-k refined icosahedron on the unit sphere, as fractions of the
    sphere's (the construction of engine/src/icosphere.cpp: midpoints pushed onto the sphere)."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    norm = lambda v: tuple(c / math.sqrt(sum(x * x for x in v)) for c in v)
    verts = [norm(v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache, nf = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                va, vb = verts[a], verts[b]
                verts.append(norm(tuple((x + y) / 2 for x, y in zip(va, vb))))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = nf
    vol = area = 0.0
    for a, b, c in faces:
        pa, pb, pc = verts[a], verts[b], verts[c]
        cross = (pb[1] * pc[2] - pb[2] * pc[1], pb[2] * pc[0] - pb[0] * pc[2], pb[0] * pc[1] - pb[1] * pc[0])
        vol += sum(x * y for x, y in zip(pa, cross)) / 6.0
        e1 = tuple(y - x for x, y in zip(pa, pb))
        e2 = tuple(y - x for x, y in zip(pa, pc))
        n = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
        area += 0.5 * math.sqrt(sum(x * x for x in n))
    return len(faces), vol / (4.0 / 3.0 * math.pi), area / (4.0 * math.pi)


def scene_at(level, out_dir):
    path = os.path.join(out_dir, f"quartz_medium_tr_r{level}.toml")
    with open(SCENE) as f:
        text = f.read()
    text, n = re.subn(r"(?m)^refinement\s*=\s*\d+", f"refinement = {level}", text)
    assert n == 1, "the scene has no refinement line"
    with open(path, "w") as f:
        f.write(text)
    return path


def run(binary, scene, seed, threads, out, kernels=None):
    report = os.path.join(out, "report.json")
    if not os.path.exists(report):
        cmd = [binary, "run", scene, "-o", out, "--seed", str(seed), "--quiet", "--threads", str(threads)]
        if kernels:
            cmd += ["--kernels", kernels]
        print("running", " ".join(cmd[2:]), file=sys.stderr, flush=True)
        subprocess.run(cmd, check=True)
    with open(report) as f:
        data = json.load(f)
    analysis = os.path.join(out, "analysis", "analysis.json")
    if not os.path.exists(analysis):
        subprocess.run([binary, "analyze", os.path.join(out, "pack.s3d"), "-o", os.path.join(out, "analysis"), "--quiet"],
                       check=True)
    with open(analysis) as f:
        data["analysis"] = json.load(f)
    return data


def mean_sd(values):
    n = len(values)
    m = sum(values) / n
    return m, (math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--levels", default="0-5")
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "accuracy"))
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "tools", "settle3d"))
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "images", "accuracy_refinement.png"))
    ap.add_argument("--variants", default="1,2", help="levels at which to compare the kernel variants")
    ap.add_argument("--seeds-at", default="5:1",
                    help="LEVEL:SEEDS,... levels run over fewer seeds (level 5 settles ~0.3 grains/s: one seed "
                         "is ~25 min)")
    args = ap.parse_args()
    seeds_at = {}
    for item in filter(None, args.seeds_at.split(",")):
        level, count = item.split(":")
        seeds_at[int(level)] = int(count)
    os.makedirs(args.out, exist_ok=True)

    # Table 1 from the construction, checked against the paper's four levels.
    paper_table1 = {0: (60.55, 76.19), 1: (87.35, 92.83), 2: (96.62, 98.12), 3: (99.14, 99.52)}
    for level, (pv, pa) in paper_table1.items():
        _, v, a = icosphere_fractions(level)
        assert abs(100 * v - pv) < 0.01 and abs(100 * a - pa) < 0.01, (level, v, a)

    # Kernel variants first (same pack, other speed; seed 1), so that a study stopped during the
    # slow levels has them.
    variants = ["batched", "batched-sse2", "batched-avx2", "batched-avx512", "reference"]
    vrows = []
    for level in span(args.variants):
        scene = scene_at(level, args.out)
        for v in variants:
            try:
                r = run(args.binary, scene, 1, args.threads, os.path.join(args.out, f"r{level}_s1_{v}"), kernels=v)
            except subprocess.CalledProcessError:
                continue  # e.g. no AVX2 on this CPU
            vrows.append((level, v, 1e3 * r["elapsed_s"] / r["grains_settled"], r["pack_hash"]))

    rows = []
    for level in span(args.levels):
        scene = scene_at(level, args.out)
        seeds = span(args.seeds)[:seeds_at.get(level, len(span(args.seeds)))]
        runs = [run(args.binary, scene, s, args.threads, os.path.join(args.out, f"r{level}_s{s}")) for s in seeds]
        faces, vol, area = icosphere_fractions(level)
        settled = [r["grains_settled"] for r in runs]
        seconds = [r["elapsed_s"] for r in runs]
        row = {
            "level": level, "faces": faces, "volume_pct": 100 * vol, "area_pct": 100 * area,
            "ms_per_grain": 1e3 * sum(seconds) / sum(settled),
            "grains_per_s": sum(settled) / sum(seconds),
            "porosity_total": mean_sd([100 * r["porosity_total"] for r in runs]),
            "porosity_window": mean_sd([100 * r["analysis"]["window"]["porosity"] for r in runs]),
            "contacts": mean_sd([r["analysis"]["window"]["contacts_per_grain"] for r in runs]),
            "jammed": sum(r["removed_jammed"] for r in runs),
            "forced": sum(r["forced_stops"] for r in runs),
            "grains": mean_sd([float(r["grains_settled"]) for r in runs]),
            "seeds": len(runs),
        }
        rows.append(row)

    print(f"Quartz medium sand tr (scenes/quartz_medium_tr.toml), seeds {args.seeds}, {args.threads} threads, "
          f"kernels batched:\n")
    print("| level | triangles | volume % | area % | ms per grain | grains/s | porosity (box) % | "
          "porosity (window) % | contacts per grain (window) | grains settled | seeds | jammed | forced stops |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['level']} | {r['faces']} | {r['volume_pct']:.2f} | {r['area_pct']:.2f} | {r['ms_per_grain']:.2f} | "
              f"{r['grains_per_s']:.0f} | {r['porosity_total'][0]:.2f} ± {r['porosity_total'][1]:.2f} | "
              f"{r['porosity_window'][0]:.2f} ± {r['porosity_window'][1]:.2f} | "
              f"{r['contacts'][0]:.2f} ± {r['contacts'][1]:.2f} | {r['grains'][0]:.0f} | {r['seeds']} | {r['jammed']} | "
              f"{r['forced']} |")

    print("\nKernel variants (seed 1, same threads):\n")
    print("| level | variant | ms per grain | pack hash |")
    print("|---|---|---|---|")
    for level, v, ms, h in vrows:
        print(f"| {level} | {v} | {ms:.2f} | {h} |")

    with open(os.path.join(args.out, "accuracy.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["level", "triangles", "volume_pct", "area_pct", "ms_per_grain", "grains_per_s", "porosity_box_mean",
                    "porosity_box_sd", "porosity_window_mean", "porosity_window_sd", "contacts_mean", "contacts_sd",
                    "jammed", "forced_stops"])
        for r in rows:
            w.writerow([r["level"], r["faces"], r["volume_pct"], r["area_pct"], r["ms_per_grain"], r["grains_per_s"],
                        *r["porosity_total"], *r["porosity_window"], *r["contacts"], r["jammed"], r["forced"]])

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("no matplotlib (apt-get install python3-matplotlib): no plot", file=sys.stderr)
        return
    levels = [r["level"] for r in rows]
    fig, ax1 = plt.subplots(figsize=(7, 4.2))
    ax1.errorbar(levels, [r["porosity_window"][0] for r in rows], yerr=[r["porosity_window"][1] for r in rows],
                 marker="o", color="tab:blue", capsize=3, label="porosity, bulk window")
    ax1.errorbar(levels, [r["porosity_total"][0] for r in rows], yerr=[r["porosity_total"][1] for r in rows],
                 marker="s", color="tab:cyan", capsize=3, label="porosity, whole box")
    ax1.set_xlabel("refinement level (triangles per grain: 20 x 4^level)")
    ax1.set_ylabel("porosity, % (mean ± sd over seeds)")
    ax2 = ax1.twinx()
    ax2.semilogy(levels, [r["ms_per_grain"] for r in rows], marker="^", color="tab:red", label="time per grain")
    ax2.set_ylabel("ms per settled grain (log)", color="tab:red")
    lines = ax1.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    labels = ax1.get_legend_handles_labels()[1] + ax2.get_legend_handles_labels()[1]
    ax1.legend(lines, labels, loc="upper center", fontsize=8)
    ax1.set_title(f"Quartz medium sand tr: what refinement costs ({args.threads} threads)")
    fig.tight_layout()
    os.makedirs(os.path.dirname(args.plot), exist_ok=True)
    fig.savefig(args.plot, dpi=110)
    print(f"\nplot: {args.plot}", file=sys.stderr)


if __name__ == "__main__":
    main()
