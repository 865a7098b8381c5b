#!/usr/bin/python3
"""Times two settle3d binaries side by side on the speed targets of docs/performance.md: each case
runs A, B, A, B, ... (alternating, so both see the same machine load), and the table gives the
median wall time of each, the ratio A/B and whether the packs agree (porosity, grains settled).

    bench/compare_binaries.py OLD NEW [--repeat 3] [--threads 2] [--cases fm_tr,medium_r2,...]
                              [--out DIR]

OLD and NEW are settle3d executables, e.g. one built from commit 1086245 in a git worktree:

    git worktree add /tmp/s3d-old 1086245 && cmake -S /tmp/s3d-old -B /tmp/s3d-old/build \\
        -DCMAKE_BUILD_TYPE=Release && cmake --build /tmp/s3d-old/build -j2 --target settle3d

Wall time and peak memory come from /usr/bin/time -v (GNU time, Debian package `time`).
Runs are written under DIR (default build/compare) and redone on every call.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "scenes")

# name: (scene[@refinement], extra run options, what the target in docs/performance.md says)
CASES = {
    "fm_tr": ("quartz_fine_medium_tr.toml", [], "0.063-0.63 mm tr, refinement 1: >= 4x"),
    "medium_r2": ("quartz_medium_tr.toml@2", [], "medium sand tr, refinement 2: >= 4x"),
    "spheres_1000": ("spheres_periodic.toml", ["--max-grains", "1000"], "near-spheres, refinement 3: >= 8x"),
    "silt": ("quartz_silt_fine_medium_tr.toml", [], "0.02-0.63 mm tr: >= 4x, peak memory <= 1 GB"),
}


def scene_file(scene, out_dir):
    """The scene's path; NAME@K is a copy of scenes/NAME at refinement K (the CLI has no override)."""
    if "@" not in scene:
        return os.path.join(SCENES, scene)
    name, level = scene.split("@")
    with open(os.path.join(SCENES, name)) as f:
        text, n = re.subn(r"(?m)^refinement\s*=\s*\d+", f"refinement = {level}", f.read())
    if n != 1:
        sys.exit(f"compare_binaries: {name} has no refinement line to override")
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, name.replace(".toml", f"_r{level}.toml"))
    with open(path, "w") as f:
        f.write(text)
    return path


def timed_run(binary, scene, extra, threads, out):
    cmd = ["/usr/bin/time", "-v", binary, "run", scene, "-o", out, "--quiet",
           "--threads", str(threads), *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"compare_binaries: {' '.join(cmd)} failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", r.stderr).group(1)
    seconds = 0.0
    for part in wall.split(":"):
        seconds = 60.0 * seconds + float(part)
    peak_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1))
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    return seconds, peak_kb / 1024.0, report


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cases", default="fm_tr,medium_r2,spheres_1000,silt")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "compare"))
    args = ap.parse_args()
    names = [c for c in args.cases.split(",") if c]
    for c in names:
        if c not in CASES:
            sys.exit(f"compare_binaries: --cases: unknown case '{c}' (known: {', '.join(CASES)})")

    print(f"{args.threads} threads, {args.repeat} alternating run(s) each; A = {args.old}, B = {args.new}\n")
    print("| case | target | A median s | B median s | A / B | A peak MB | B peak MB | porosity A | porosity B | "
          "grains A | grains B |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        scene, extra, target = CASES[name]
        scene = scene_file(scene, args.out)
        times = {"A": [], "B": []}
        peaks = {"A": [], "B": []}
        reports = {}
        for i in range(args.repeat):
            for label, binary in (("A", args.old), ("B", args.new)):
                out = os.path.join(args.out, f"{name}_{label}_{i}")
                seconds, peak, report = timed_run(binary, scene, extra, args.threads, out)
                print(f"  {name} {label} run {i + 1}: {seconds:.2f} s, {peak:.0f} MB", file=sys.stderr, flush=True)
                times[label].append(seconds)
                peaks[label].append(peak)
                reports[label] = report
        a, b = statistics.median(times["A"]), statistics.median(times["B"])
        print(f"| {name} | {target} | {a:.2f} | {b:.2f} | {a / b:.2f} | {max(peaks['A']):.0f} | "
              f"{max(peaks['B']):.0f} | {reports['A']['porosity_total']:.6f} | {reports['B']['porosity_total']:.6f} | "
              f"{reports['A']['grains_settled']} | {reports['B']['grains_settled']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
