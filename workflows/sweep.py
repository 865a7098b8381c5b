"""Helpers of the sweep workflow (workflows/Snakefile), importable and runnable on their own:

- `expand_sweep(config)`: the runs a sweep file lists (scene x seeds x overrides), each with a
  job path that names scene, overrides and seed;
- `write_scene(run, path)`: the scene file of one run, the overrides applied (keys as in the
  the scene table of docs/scenes.md, so settle3d's located errors name the same keys);
- `memory_mb(run)`: a memory estimate for the job's scheduler, from the grain count the scene's
  box and mass spectrum imply and the refinement's vertex count (docs/sweeps.md);
- `gather(job_dirs, csv_path, md_path)`: one CSV row per run, and a markdown table of means and
  standard deviations per scene and overrides.

Only the Python standard library (tomllib reads the scene; the writer below covers the TOML a
scene file uses: tables, arrays of tables, inline tables, arrays, strings, numbers, booleans).
"""
import csv
import json
import math
import os
import statistics
import tomllib

# DIN 4022 fractions (engine/grains/din4022.cpp), mm.
DIN4022 = {
    "fine_silt": (0.002, 0.0063), "medium_silt": (0.0063, 0.02), "coarse_silt": (0.02, 0.063),
    "fine_sand": (0.063, 0.2), "medium_sand": (0.2, 0.63), "coarse_sand": (0.63, 2.0), "fine_gravel": (2.0, 6.3),
}
OVERRIDES = ("refinement", "processes", "box", "sides", "max_grains")


class SweepError(Exception):
    """A sweep file problem: names the file, the run and the key."""


# ---- the sweep file --------------------------------------------------------------------------

def _as_list(value):
    return value if isinstance(value, list) else [value]


def _seeds(value, where):
    if isinstance(value, str) and "-" in value:
        a, b = value.split("-", 1)
        try:
            first, last = int(a), int(b)
        except ValueError:
            raise SweepError(f"{where}: seeds: \"{value}\" is not a range like 1-5") from None
        if first < 0 or last < first:
            # "5-1" was an empty range: an empty sweep and an empty summary, with exit 0.
            raise SweepError(f"{where}: seeds: \"{value}\" is an empty range (the first seed must be >= 0 and at most "
                             f"the last, like 1-5)")
        return list(range(first, last + 1))
    seeds = _as_list(value)
    if not seeds:
        raise SweepError(f"{where}: seeds: the list is empty (give seeds like [1, 2] or 1-5)")
    for s in seeds:
        if not isinstance(s, int) or isinstance(s, bool) or s < 0:
            raise SweepError(f"{where}: seeds: {s!r} is not a seed (integer >= 0)")
    return seeds


def _tag(key, value):
    if key == "refinement":
        return f"r{value}"
    if key == "processes":
        return "".join(p[0] for p in value)  # translation, rotation, sliding -> t, tr, trs
    if key == "box":
        return "box" + "x".join(f"{v:g}" for v in value)
    if key == "sides":
        return value
    if key == "max_grains":
        return f"n{value}"
    raise KeyError(key)


def expand_sweep(config, sweep_file="sweep file", root="."):
    """The runs of a sweep: a list of dicts with scene (path), seed, the overrides, and job (the
    relative output folder: scene stem, one tag per override, seed)."""
    runs = config.get("runs")
    if not isinstance(runs, list) or not runs:
        raise SweepError(f"{sweep_file}: runs: missing or empty (a list of {{scene, seeds, ...}})")
    out, seen = [], set()
    for i, entry in enumerate(runs):
        where = f"{sweep_file}: runs[{i}]"
        if not isinstance(entry, dict):
            raise SweepError(f"{where}: must be a table with scene and seeds")
        unknown = set(entry) - {"scene", "seeds", *OVERRIDES}
        if unknown:
            raise SweepError(f"{where}: unknown key {sorted(unknown)[0]} (known: scene, seeds, {', '.join(OVERRIDES)})")
        if "scene" not in entry:
            raise SweepError(f"{where}: scene: missing (a scene file, relative to the repository)")
        scene = os.path.join(root, entry["scene"])
        if not os.path.isfile(scene):
            raise SweepError(f"{where}: scene: {entry['scene']} does not exist")
        seeds = _seeds(entry.get("seeds", [1]), where)
        # Each override may be one value or a list of values; the runs are their product.
        combos = [{}]
        for key in OVERRIDES:
            if key not in entry:
                continue
            values = entry[key]
            if key in ("processes", "box"):  # a list already: a list of lists gives several
                values = values if values and isinstance(values[0], list) else [values]
            else:
                values = _as_list(values)
            combos = [dict(c, **{key: v}) for c in combos for v in values]
        stem = os.path.splitext(os.path.basename(scene))[0]
        for combo in combos:
            tags = [_tag(k, combo[k]) for k in OVERRIDES if k in combo]
            group = "_".join([stem, *tags])
            for seed in seeds:
                job = f"{group}/seed{seed}"
                if job in seen:
                    continue
                seen.add(job)
                out.append({"scene": scene, "seed": seed, "group": group, "job": job, **combo})
    return out


# ---- one run's scene -------------------------------------------------------------------------

def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # TOML basic strings share JSON's escapes
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def toml_text(data):
    lines = []
    for key, value in data.items():
        if not isinstance(value, (dict, list)) or (isinstance(value, list) and not all(isinstance(x, dict) for x in value)):
            lines.append(f"{json.dumps(key)} = {_toml_value(value)}")
    for key, value in data.items():
        if isinstance(value, dict):
            lines.append(f"\n[{key}]")
            lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            for item in value:
                lines.append(f"\n[[{key}]]")
                lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


def scene_data(run):
    with open(run["scene"], "rb") as f:
        data = tomllib.load(f)
    data.setdefault("run", {})
    data["run"]["seed"] = run["seed"]
    for key in ("refinement", "processes", "max_grains"):
        if key in run:
            data["run"][key] = run[key]
    if "box" in run:
        data.setdefault("box", {})["size"] = run["box"]
    if "sides" in run:
        data.setdefault("boundaries", {})["sides"] = run["sides"]
    return data


def write_scene(run, path):
    text = f"# {run['job']}: {os.path.relpath(run['scene'])} with the sweep's overrides\n" + toml_text(scene_data(run))
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


# ---- resources -------------------------------------------------------------------------------

def expected_grains(data):
    """Grains a full box holds: 55 % solids by volume (our tr packs: 45-55 % porous), split by
    the mass spectrum, each fraction's grains at its mean sieve diameter (sphere volume). A
    layered scene sums its beds, each its slab of the box with its own grains."""
    box = data.get("box", {}).get("size", [3.0, 3.0, 3.0])
    if "layer" in data:
        beds, bottom = [], 0.0
        for layer in data["layer"]:
            top = layer.get("top", box[1])
            beds.append((top - bottom, layer.get("grain", [])))
            bottom = top
    else:
        beds = [(box[1], data.get("grain", []))]
    grains = 0.0
    for height, kinds in beds:
        solids = 0.55 * box[0] * height * box[2]
        for kind in kinds:
            classes = []
            for name, percent in kind.get("mass_percent", {}).items():
                lo, hi = DIN4022.get(name, (0.2, 0.63))
                classes.append(((lo + hi) / 2.0, percent))
            for f in kind.get("fractions", []):
                classes.append(((f["min"] + f["max"]) / 2.0, f["mass_percent"]))
            for d, percent in classes:
                grains += solids * percent / 100.0 / (math.pi / 6.0 * d ** 3)
    return int(min(grains, data.get("run", {}).get("max_grains", 100000)))


def threads_for(run, max_threads):
    """Threads for a job with `threads: auto`: one below 2,000 expected grains (a 3 mm box of
    medium sand re-settles 23 % of its grains with two threads, docs/pathway.md: a second job on
    the core does more), else max_threads (the 0.063-0.63 mm model gains 1.8x from two)."""
    return 1 if expected_grains(scene_data(run)) < 2000 else max(1, int(max_threads))


def memory_mb(run):
    """Peak memory estimate: 200 MB + 0.5 kB per grain vertex, times 1.5 (measured: 680 MB for the
    27,902 grains x 42 vertices of the silt model, 1.5-1.8 GB for 5,600 x 642 in the sphere
    check, docs/performance.md)."""
    data = scene_data(run)
    vertices = 10 * 4 ** data["run"].get("refinement", 1) + 2
    return int(1.5 * (200 + 0.5e-3 * expected_grains(data) * vertices))


# ---- gathering -------------------------------------------------------------------------------

COLUMNS = [
    ("grains_in_box", lambda r, a: r["grains"]), ("grains_settled", lambda r, a: r["grains_settled"]),
    ("porosity_total", lambda r, a: r["porosity_total"]), ("porosity_effective", lambda r, a: r["porosity_effective"]),
    ("grain_volume_mm3", lambda r, a: r["grain_volume_mm3"]), ("inner_surface_mm2", lambda r, a: r["inner_surface_mm2"]),
    ("porosity_2d_mean", lambda r, a: a.get("porosity_2d_mean")),
    ("window_porosity", lambda r, a: a["window"]["porosity"]),
    ("contacts_per_grain_window", lambda r, a: a["window"]["contacts_per_grain"]),
    ("sorting_p75_over_p25", lambda r, a: r["trask_sorting"]["paper_P75_over_P25"]),
    ("removed_sliding", lambda r, a: r["removed_sliding"]), ("removed_jammed", lambda r, a: r["removed_jammed"]),
    ("forced_stops", lambda r, a: r["forced_stops"]), ("elapsed_s", lambda r, a: r["elapsed_s"]),
    ("pack_hash", lambda r, a: r["pack_hash"]),
]


def gather(job_dirs, csv_path, md_path):
    rows = []
    for d in job_dirs:
        with open(os.path.join(d, "report.json")) as f:
            report = json.load(f)
        with open(os.path.join(d, "analysis", "analysis.json")) as f:
            analysis = json.load(f)
        group, seed = os.path.normpath(d).split(os.sep)[-2:]
        row = {"group": group, "seed": int(seed.removeprefix("seed")), "refinement": report["refinement"],
               "processes": "+".join(report["processes"]), "box_mm": "x".join(f"{v:g}" for v in report["box_mm"])}
        for name, get in COLUMNS:
            row[name] = get(report, analysis)
        rows.append(row)
    rows.sort(key=lambda r: (r["group"], r["seed"]))
    for path, text in ((csv_path, _csv_text(rows)), (md_path, _markdown(rows))):
        tmp = path + ".tmp"
        with open(tmp, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    return rows


def _csv_text(rows):
    import io
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=list(rows[0].keys()) if rows else ["group"])
    w.writeheader()
    w.writerows(rows)
    return out.getvalue()


def _markdown(rows):
    def ms(values, scale=1.0, digits=2):
        values = [scale * v for v in values]
        if len(values) == 1:
            return f"{values[0]:.{digits}f}"
        return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"

    lines = ["| run | seeds | G in box (settled) | V [mm³] | Pt / Pe [%] | S [mm²] | window porosity [%] | "
             "contacts (window) | forced stops | s per run |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    groups = {}
    for r in rows:
        groups.setdefault(r["group"], []).append(r)
    for name, rs in groups.items():
        col = lambda k: [float(r[k]) for r in rs]
        lines.append(
            f"| {name} | {len(rs)} | {ms(col('grains_in_box'), digits=0)} ({ms(col('grains_settled'), digits=0)}) | "
            f"{ms(col('grain_volume_mm3'))} | {ms(col('porosity_total'), 100)} / {ms(col('porosity_effective'), 100)} | "
            f"{ms(col('inner_surface_mm2'), digits=1)} | {ms(col('window_porosity'), 100, 1)} | "
            f"{ms(col('contacts_per_grain_window'))} | {int(sum(col('forced_stops')))} | {ms(col('elapsed_s'), digits=1)} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    import argparse
    import sys
    ap = argparse.ArgumentParser(description="gather a sweep's runs: sweep.py gather OUT JOBDIR...")
    ap.add_argument("command", choices=["gather"])
    ap.add_argument("out")
    ap.add_argument("jobs", nargs="+")
    a = ap.parse_args()
    gather(a.jobs, os.path.join(a.out, "summary.csv"), os.path.join(a.out, "summary.md"))
    sys.exit(0)
