#!/usr/bin/python3
"""Pictures of every grain shape settle3d makes, for docs/grains.md ("Shapes").

    bench/shape_gallery.py --settle3d build/tools/settle3d [--out docs/images]

For each shape (the morphed icosphere presets, the parametric families, shapes from the OBJ files
in scenes/shapes/), settles the first 24 grains of a tr pack of that one shape (a 1.5 mm box
with periodic sides, 0.4-0.5 mm grains) and ray-traces them with `settle3d render`:
shape_<name>.png. Takes a few seconds.
"""
import argparse
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SHAPES = {
    "quartz": 'type = "quartz"\nrefinement = 3',
    "feldspar": 'type = "feldspar"\nrefinement = 3',
    "mica": 'type = "mica"\nrefinement = 3',
    "ellipsoid": 'type = "quartz"\nshape = "ellipsoid"\naxis_ratios = [1.0, 0.7, 0.5]\nrefinement = 3',
    "superellipsoid_cube": 'type = "quartz"\nshape = "superellipsoid"\naxis_ratios = [1.0, 1.0, 1.0]\nblockiness = 8\nrefinement = 3',
    "superellipsoid_plate": 'type = "quartz"\nshape = "superellipsoid"\naxis_ratios = [1.0, 1.0, 0.3]\nblockiness = 4\nrefinement = 3',
    "sand_angular": 'type = "quartz"\nshape = "sand_grain"\nsphericity = 0.6\nroundness = 0.0\nvariants = 8\nrefinement = 3',
    "sand_rounded": 'type = "quartz"\nshape = "sand_grain"\nsphericity = 0.6\nroundness = 0.7\nvariants = 8\nrefinement = 3',
    "files": 'type = "feldspar"\nshape = "%s"' % os.path.join(ROOT, "scenes", "shapes"),
}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--settle3d", required=True)
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        for name, keys in SHAPES.items():
            scene = os.path.join(work, name + ".toml")
            with open(scene, "w") as f:
                f.write('[box]\nsize = [1.5, 1.5, 1.5]\n[run]\nseed = 4\nmax_grains = 24\n'
                        'processes = ["translation", "rotation"]\n[boundaries]\nsides = "periodic"\n'
                        "[[grain]]\n%s\nfractions = [{ min = 0.4, max = 0.5, mass_percent = 100.0 }]\n" % keys)
            out = os.path.join(work, name)
            r = subprocess.run([args.settle3d, "run", scene, "-o", out, "--quiet"], capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"{name}: settle3d run failed:\n{r.stderr}")
            png = os.path.join(args.out, "shape_%s.png" % name)
            subprocess.run([args.settle3d, "render", os.path.join(out, "pack.s3d"), "-o", png, "--size", "400x300"],
                           check=True, capture_output=True)
            print(png)


if __name__ == "__main__":
    main()
