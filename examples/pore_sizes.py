#!/usr/bin/python3
"""Builds a pack with `import settle3d`, voxelises it and measures the pore space with scipy:
the connected porosity (pore voxels joined to the top face of the box through pore voxels) and a
pore-size distribution (the local thickness by the Euclidean distance transform: each pore
voxel's distance to the nearest grain voxel, i.e. the radius of the largest ball centred there),
written as a histogram plot.

    PYTHONPATH=build/python/settle3d_pkg python3 examples/pore_sizes.py [SCENE] [--voxel 0.01] [-o pore_sizes.png]

Needs Debian's python3-numpy, python3-scipy, python3-matplotlib.
"""
import argparse
import os

import numpy as np
from scipy import ndimage

import settle3d

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "scenes", "default.toml"))
    ap.add_argument("--voxel", type=float, default=0.01, help="voxel size, mm")
    ap.add_argument("-o", "--out", default="pore_sizes.png")
    args = ap.parse_args()

    pack = settle3d.run(settle3d.Scene.load(args.scene),
                        progress=lambda p: print(f"\r{p['settled']} grains settled", end="", flush=True))
    print(f"\r{len(pack)} grains settled; porosity {pack.analyze()['porosity_total']:.4f} (exact)")

    pore = pack.voxels(args.voxel, pore_value=1).astype(bool)  # axes x, y (vertical), z
    print(f"voxel image {pore.shape}, porosity {pore.mean():.4f}")

    # Connected porosity: pore clusters (6-connected) that reach the top face (y = max).
    labels, count = ndimage.label(pore)
    top = np.unique(labels[:, -1, :])
    connected = np.isin(labels, top[top > 0])
    print(f"{count} pore clusters; connected to the top: {connected.mean():.4f} of the box "
          f"({connected.sum() / pore.sum():.4f} of the pore space)")

    # Pore sizes: distance of each pore voxel to the nearest grain voxel, in mm (the pores'
    # local radius); a diameter histogram weighted by pore volume.
    radius = ndimage.distance_transform_edt(pore) * args.voxel
    diameters = 2.0 * radius[pore]
    print(f"pore diameter (local): median {np.median(diameters):.4f} mm, 90 % below "
          f"{np.percentile(diameters, 90):.4f} mm")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.hist(diameters, bins=60, density=True, color="tab:blue")
    ax.set_xlabel("local pore diameter (2 x distance to the nearest grain), mm")
    ax.set_ylabel("fraction of pore volume per mm")
    ax.set_title(f"{os.path.basename(args.scene)}: {len(pack)} grains, voxel {args.voxel} mm")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"plot: {args.out}")


if __name__ == "__main__":
    main()
