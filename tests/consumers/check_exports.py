#!/usr/bin/python3
"""Opens settle3d's exports in the programs they are written for and checks counts and volumes
against the pack's own figures (grains.csv, mesh.json, the export's summary line).

    check_exports.py CONSUMER --settle3d BIN --scenes DIR --work DIR

CONSUMER is one of:
  vtk     VTK's Python readers: .vtp (vtkXMLPolyDataReader), .vtu (vtkXMLUnstructuredGridReader,
          radius ratios against vtkMeshQuality), .mhd (vtkMetaImageReader), .wrl (vtkVRMLImporter)
  meshio  meshio: .vtu, TetGen .node/.ele, binary STL, OBJ
  tetgen  Debian's tetgen program on the exported .poly

Exit 0: all checks hold; 1: a check failed (each failure printed); 77: the consumer is not
installed (ctest reports the test as skipped; scripts/test.sh installs them on Debian).
Uses only Debian's python3 packages (python3-vtk9, python3-meshio, python3-numpy, tetgen).
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

SKIP = 77
failures = []


def check(condition, what):
    print(("ok    " if condition else "FAIL  ") + what)
    if not condition:
        failures.append(what)


def close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        print("command failed:", " ".join(cmd), "\n", r.stdout, r.stderr)
        sys.exit(1)
    return r.stdout


def pack_fixture(args):
    """A small rotation pack (translation and rotation, 60 grains), its analysis and exports."""
    work = args.work
    os.makedirs(work, exist_ok=True)
    pack = os.path.join(work, "out", "pack.s3d")
    if not os.path.exists(pack):
        run([args.settle3d, "run", os.path.join(args.scenes, "quartz_medium_tr.toml"), "-o",
             os.path.join(work, "out"), "--max-grains", "60", "--seed", "3", "--quiet", "--threads", "2"])
    run([args.settle3d, "analyze", pack, "-o", os.path.join(work, "an"), "--quiet"])
    with open(os.path.join(work, "an", "grains.csv")) as f:
        grains = list(csv.DictReader(f))
    return pack, grains


def mixed_fixture(args):
    """A pack of grains with different meshes (scenes/mixed_shapes_tr.toml: level-3 quartz,
    level-1 mica, feldspar from OBJ files), 60 grains, its grains.csv and each grain's triangle
    count (from the OBJ export's `o` blocks, read as text)."""
    work = os.path.join(args.work, "mixed")
    pack = os.path.join(work, "out", "pack.s3d")
    if not os.path.exists(pack):
        run([args.settle3d, "run", os.path.join(args.scenes, "mixed_shapes_tr.toml"), "-o",
             os.path.join(work, "out"), "--max-grains", "60", "--quiet", "--threads", "2"])
        run([args.settle3d, "analyze", pack, "-o", os.path.join(work, "an"), "--quiet"])
        run([args.settle3d, "export", pack, "--format", "obj", "-o", os.path.join(work, "pack.obj")])
    with open(os.path.join(work, "an", "grains.csv")) as f:
        grains = list(csv.DictReader(f))
    faces = []
    with open(os.path.join(work, "pack.obj")) as f:
        for line in f:
            if line.startswith("o "):
                faces.append(0)
            elif line.startswith("f "):
                faces[-1] += 1
    return pack, grains, faces


def export(args, pack, fmt, out, *extra):
    return run([args.settle3d, "export", pack, "--format", fmt, "-o", os.path.join(args.work, out), *extra])


def mesh(args, pack):
    d = os.path.join(args.work, "mesh")
    if not os.path.exists(os.path.join(d, "mesh.json")):
        run([args.settle3d, "mesh", pack, "-o", d])
    with open(os.path.join(d, "mesh.json")) as f:
        return d, json.load(f)


def signed_volumes(points, triangles, owner, n):
    """Divergence theorem per owner: sum of a . (b x c) / 6 over each owner's triangles."""
    import numpy as np
    a, b, c = (points[triangles[:, k]] for k in range(3))
    v6 = np.einsum("ij,ij->i", a, np.cross(b, c))
    return np.bincount(owner, weights=v6, minlength=n) / 6.0


def tet_volumes(points, tets):
    import numpy as np
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


# ---- VTK -------------------------------------------------------------------------------------

def consumer_vtk(args):
    try:
        import numpy as np
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError as e:
        print("skipped: VTK's Python modules are not installed (apt-get install python3-vtk9):", e)
        return SKIP
    print("VTK", vtk.vtkVersion.GetVTKVersion())
    pack, grains = pack_fixture(args)
    n = len(grains)
    volume = np.array([float(g["volume_mm3"]) for g in grains])

    # .vtp: one cell per triangle, the grain's figures per cell, closed surfaces of the right volume.
    export(args, pack, "vtp", "pack.vtp")
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(args.work, "pack.vtp"))
    r.Update()
    poly = r.GetOutput()
    cells = poly.GetNumberOfCells()
    check(cells > 0 and cells % n == 0, f"vtp: {cells} triangles, a whole number per grain ({n} grains)")
    cd = poly.GetCellData()
    names = sorted(cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays()))
    check(names == sorted(["grain_id", "type_id", "volume_mm3", "sieve_diameter_mm", "max_diameter_mm", "colour"]),
          f"vtp: cell arrays {names}")
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
    conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    gid = vtk_to_numpy(cd.GetArray("grain_id")).astype(int)
    v = signed_volumes(points, conn, gid, n)
    check(np.allclose(v, volume, rtol=1e-9, atol=0), "vtp: each grain's enclosed volume = grains.csv volume_mm3 (1e-9)")
    check(np.allclose(vtk_to_numpy(cd.GetArray("volume_mm3"))[::cells // n], volume, rtol=1e-15),
          "vtp: volume_mm3 array = grains.csv")
    check(np.allclose(vtk_to_numpy(cd.GetArray("sieve_diameter_mm"))[::cells // n],
                      [float(g["sieve_mm"]) for g in grains], rtol=1e-15), "vtp: sieve_diameter_mm = grains.csv sieve_mm")
    check(np.allclose(vtk_to_numpy(cd.GetArray("max_diameter_mm"))[::cells // n],
                      [float(g["max_diameter_mm"]) for g in grains], rtol=1e-15),
          "vtp: max_diameter_mm = grains.csv max_diameter_mm")

    # .ply (binary, float32 points) through vtkPLYReader: each grain's points (by grain_id) close
    # surfaces of its volume to float precision, colours by type.
    export(args, pack, "ply", "pack.ply")
    r = vtk.vtkPLYReader()
    r.SetFileName(os.path.join(args.work, "pack.ply"))
    r.Update()
    ply = r.GetOutput()
    check(ply.GetNumberOfCells() == cells and ply.GetNumberOfPoints() == poly.GetNumberOfPoints(),
          f"ply (vtkPLYReader): {ply.GetNumberOfCells()} triangles and {ply.GetNumberOfPoints()} points, as the vtp")
    pp = vtk_to_numpy(ply.GetPoints().GetData()).astype(float)
    pconn = vtk_to_numpy(ply.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    pd = ply.GetPointData()
    pnames = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
    check("RGB" in pnames, f"ply: point arrays {pnames} hold the colours (RGB)")
    check(np.array_equal(pconn, conn), "ply: the same triangles as the vtp")
    check(np.allclose(pp, points, rtol=0, atol=2e-7 * np.abs(points).max()), "ply: points = vtp points to float32")
    pv = signed_volumes(pp, pconn, gid, n)
    check(np.allclose(pv, volume, rtol=1e-5), "ply: each grain's enclosed volume = grains.csv volume_mm3 (1e-5, float32)")

    # .vtp of grains with different meshes: each grain's cells (by grain_id) enclose its volume.
    mpack, mgrains, mfaces = mixed_fixture(args)
    export(args, mpack, "vtp", "mixed.vtp")
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(args.work, "mixed.vtp"))
    r.Update()
    mpoly = r.GetOutput()
    mgid = vtk_to_numpy(mpoly.GetCellData().GetArray("grain_id")).astype(int)
    mconn = vtk_to_numpy(mpoly.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    mpoints = vtk_to_numpy(mpoly.GetPoints().GetData()).astype(float)
    counts = np.bincount(mgid, minlength=len(mgrains))
    check(len(set(counts.tolist())) >= 3 and counts.tolist() == mfaces,
          f"vtp mixed: per-grain triangle counts {sorted(set(counts.tolist()))} = the OBJ export's")
    mv = signed_volumes(mpoints, mconn, mgid, len(mgrains))
    check(np.allclose(mv, [float(g["volume_mm3"]) for g in mgrains], rtol=1e-9, atol=0),
          "vtp mixed: each grain's enclosed volume = grains.csv volume_mm3 (1e-9)")

    # .mhd: VTK reads the header (the Unit key and the comment after ElementDataFile do not
    # disturb it), the image's porosity is the one the export printed.
    for flags, spacing_expected in ((["--units", "mm"], 0.05), (["--for", "pnextract"], 50.0),
                                    (["--for", "porespy"], 5e-05)):
        base = "vox_" + flags[-1]
        line = export(args, pack, "raw", base, "--voxel", "0.05", *flags)
        porosity = float(line.split("porosity ")[1].split(" %")[0]) / 100.0
        m = vtk.vtkMetaImageReader()
        m.SetFileName(os.path.join(args.work, base + ".mhd"))
        m.Update()
        img = m.GetOutput()
        dims = img.GetDimensions()
        check(dims == (60, 60, 60), f"mhd {flags}: dimensions {dims} (3 mm / 0.05 mm)")
        check(close(img.GetSpacing()[0], spacing_expected, 1e-12),
              f"mhd {flags}: spacing {img.GetSpacing()[0]} in the header's unit ({spacing_expected})")
        values = vtk_to_numpy(img.GetPointData().GetScalars())
        pore = 1 if "porespy" in flags else 0
        check(abs(np.mean(values == pore) - porosity) < 6e-5,
              f"mhd {flags}: pore fraction {np.mean(values == pore):.5f} = printed porosity {porosity:.5f}")

    # diagenesis.mhd: the labelled image in VTK, label counts and porosity as diagenesis.json.
    # (The small test pack fills a fifth of its box: --force, since only the file format is judged.)
    ddir = os.path.join(args.work, "diagenesis")
    run([args.settle3d, "diagenesis", pack, "-o", ddir, "--voxel", "0.05", "--compaction", "0.1",
         "--porosity", "0.2", "--clay-coat", "0.05", "--quiet", "--force"])
    dj = json.load(open(os.path.join(ddir, "diagenesis.json")))
    m = vtk.vtkMetaImageReader()
    m.SetFileName(os.path.join(ddir, "diagenesis.mhd"))
    m.Update()
    img = m.GetOutput()
    check(list(img.GetDimensions()) == dj["dims"], f"diagenesis mhd: dimensions {img.GetDimensions()} = json {dj['dims']}")
    labels = vtk_to_numpy(img.GetPointData().GetScalars())
    counts = np.bincount(labels, minlength=6)
    check(all(int(counts[v]) == dj["voxels"][name] for name, v in dj["labels"].items()),
          f"diagenesis mhd: label counts {counts.tolist()} = json {dj['voxels']}")
    check(abs(np.mean(labels == 0) - 0.2) < 0.002, f"diagenesis mhd: pore fraction {np.mean(labels == 0):.4f} ~ 0.2")
    check(close(img.GetSpacing()[1], 0.05, 1e-12) and close(dj["box_mm"][1], 2.7, 1e-12),
          "diagenesis mhd: spacing 0.05 mm, compacted box 2.7 mm high")

    # properties' fields (.vti) of the diagenesis image in VTK's XML reader: the image's labels, and
    # the mean of the velocity field (1 Pa/m, 1 Pa s) is the Darcy velocity, i.e. properties.json's k.
    pdir = os.path.join(args.work, "properties")
    run([args.settle3d, "properties", os.path.join(ddir, "diagenesis.mhd"), "-o", pdir, "--axes", "x",
         "--compute", "permeability,formation_factor", "--fields", "--tolerance", "1e-9", "--quiet"])
    pj = json.load(open(os.path.join(pdir, "properties.json")))
    x = vtk.vtkXMLImageDataReader()
    x.SetFileName(os.path.join(pdir, "fields_x.vti"))
    x.Update()
    fields = x.GetOutput()
    dims = [d - 1 for d in fields.GetDimensions()]  # cells: points - 1
    check(dims == dj["dims"], f"vti: {dims} cells = the image's {dj['dims']}")
    vlabels = vtk_to_numpy(fields.GetCellData().GetArray("label"))
    check(np.array_equal(np.bincount(vlabels, minlength=6)[:6], counts[:6]), "vti: label counts as the diagenesis image's")
    vel = vtk_to_numpy(fields.GetCellData().GetArray("velocity"))
    check(vel.shape == (int(np.prod(dims)), 3), f"vti: velocity has 3 components per cell {vel.shape}")
    k = pj["permeability_m2"]["x"]
    check(close(float(vel[:, 0].mean()), k, 1e-5),
          f"vti: mean velocity {vel[:, 0].mean():.6g} m/s at 1 Pa/m = permeability {k:.6g} m2")
    check(bool(np.all(vel[vlabels != 0] == 0)), "vti: no velocity inside grains, cement or clay")
    check(fields.GetCellData().GetArray("potential") is not None, "vti: the formation factor's potential is there")

    # .vtu of the mesh: counts as mesh.json, volumes fill the box, VTK's own radius ratio agrees.
    d, mj = mesh(args, pack)
    u = vtk.vtkXMLUnstructuredGridReader()
    u.SetFileName(os.path.join(d, "pack.vtu"))
    u.Update()
    grid = u.GetOutput()
    check(grid.GetNumberOfCells() == mj["tetrahedra"] and grid.GetNumberOfPoints() == mj["nodes"],
          f"vtu: {grid.GetNumberOfCells()} tetrahedra, {grid.GetNumberOfPoints()} nodes as mesh.json")
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    tets = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 4)
    vol = tet_volumes(pts, tets)
    region = vtk_to_numpy(grid.GetCellData().GetArray("region"))
    grain = vtk_to_numpy(grid.GetCellData().GetArray("grain"))
    check(bool(np.all(vol > 0)), "vtu: every tetrahedron has positive volume in VTK's orientation")
    check(bool(np.all((region == 0) == (grain == -1)) and np.all(grain[region > 0] == region[region > 0] - 1)),
          "vtu: grain = region - 1, pore region 0 = grain -1")
    check(close(vol[region == 0].sum(), mj["pore_volume_mm3"], 1e-9),
          f"vtu: pore tetrahedra {vol[region == 0].sum():.9g} mm3 = mesh.json {mj['pore_volume_mm3']:.9g}")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    check(close(vol.sum(), float(np.prod(hi - lo)), 1e-9), "vtu: all tetrahedra fill the meshed box")
    per_grain = np.bincount(grain[grain >= 0], weights=vol[grain >= 0], minlength=n)
    check(np.allclose(per_grain, volume, rtol=0.02), "vtu: each grain's tetrahedra within 2 % of its volume (nodes merged)")
    q = vtk.vtkMeshQuality()
    q.SetInputData(grid)
    q.SetTetQualityMeasureToRadiusRatio()
    q.Update()
    vtk_ratio = vtk_to_numpy(q.GetOutput().GetCellData().GetArray("Quality"))
    ours = vtk_to_numpy(grid.GetCellData().GetArray("radius_ratio"))
    finite = ours < 1e12
    check(np.allclose(ours[finite], vtk_ratio[finite], rtol=1e-6), "vtu: radius_ratio = vtkMeshQuality's radius ratio (1e-6)")
    check(close(float(ours.max()), mj["quality"]["radius_ratio_max"], 1e-12), "vtu: largest radius ratio = mesh.json's")

    # .wrl: one shape per grain.
    export(args, pack, "wrl", "pack.wrl")
    ren = vtk.vtkRenderer()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    imp = vtk.vtkVRMLImporter()
    imp.SetFileName(os.path.join(args.work, "pack.wrl"))
    imp.SetRenderWindow(win)
    imp.Update()
    actors = ren.GetActors()
    actors.InitTraversal()
    triangles = 0
    for _ in range(actors.GetNumberOfItems()):
        triangles += actors.GetNextActor().GetMapper().GetInput().GetNumberOfCells()
    check(actors.GetNumberOfItems() == n, f"wrl: {actors.GetNumberOfItems()} shapes for {n} grains")
    check(triangles == cells, f"wrl: {triangles} triangles as the vtp")
    return 0


# ---- meshio ----------------------------------------------------------------------------------

def consumer_meshio(args):
    try:
        import meshio
        import numpy as np
    except ImportError as e:
        print("skipped: meshio is not installed (apt-get install python3-meshio):", e)
        return SKIP
    print("meshio", meshio.__version__, "(Debian 12's python3-meshio 7.0.0 reports 5.0.0)")
    pack, grains = pack_fixture(args)
    n = len(grains)
    volume = np.array([float(g["volume_mm3"]) for g in grains])
    d, mj = mesh(args, pack)

    # .ply: meshio reads the binary PLY, its per-vertex grain_id and colours.
    export(args, pack, "ply", "pack.ply")
    ply = meshio.read(os.path.join(args.work, "pack.ply"))
    tri = ply.cells_dict["triangle"]
    gid = np.asarray(ply.point_data["grain_id"]).astype(int)
    check(len(tri) % n == 0 and gid.max() == n - 1, f"meshio ply: {len(tri)} triangles, grain ids 0..{gid.max()}")
    check(all(k in ply.point_data for k in ("red", "green", "blue")), f"meshio ply: colours {sorted(ply.point_data)}")
    pv = signed_volumes(ply.points.astype(float), tri, gid[tri[:, 0]], n)
    check(np.allclose(pv, volume, rtol=1e-5), "meshio ply: each grain's enclosed volume = grains.csv (1e-5)")

    vtu = meshio.read(os.path.join(d, "pack.vtu"))
    tets = vtu.cells_dict["tetra"]
    check(len(tets) == mj["tetrahedra"] and len(vtu.points) == mj["nodes"], f"meshio vtu: {len(tets)} tetrahedra")
    region = vtu.cell_data_dict["region"]["tetra"]
    vol = tet_volumes(vtu.points, tets)
    check(close(vol[region == 0].sum(), mj["pore_volume_mm3"], 1e-9), "meshio vtu: pore volume = mesh.json")

    tg = meshio.read(os.path.join(d, "pack.node"), file_format="tetgen")
    tg_tets = tg.cells_dict["tetra"]
    check(len(tg_tets) == len(tets) and np.array_equal(tg_tets, tets), "meshio tetgen .node/.ele: same tetrahedra as the vtu")
    check(np.array_equal(tg.points, vtu.points), "meshio tetgen .node/.ele: same nodes as the vtu")

    export(args, pack, "stl", "pack.stl")
    stl = meshio.read(os.path.join(args.work, "pack.stl"))
    tri = stl.cells_dict["triangle"]
    check(len(tri) % n == 0, f"meshio stl: {len(tri)} triangles, a whole number per grain")
    per = len(tri) // n
    owner = np.repeat(np.arange(n), per)
    # STL stores float32: volumes to float precision.
    v = signed_volumes(stl.points.astype(float), tri, owner, n)
    check(np.allclose(v, volume, rtol=1e-5), "meshio stl: each grain's volume = grains.csv (float32, 1e-5)")

    export(args, pack, "obj", "pack.obj")
    obj = meshio.read(os.path.join(args.work, "pack.obj"))
    otri = obj.cells_dict["triangle"]
    v = signed_volumes(obj.points.astype(float), otri, np.repeat(np.arange(n), len(otri) // n), n)
    check(len(otri) == len(tri) and np.allclose(v, volume, rtol=1e-9), "meshio obj: triangles and volumes = grains.csv")

    # Grains with different meshes: the triangles of grain g follow those of grain g - 1 in both
    # files, as many as its `o` block in the OBJ has.
    mpack, mgrains, mfaces = mixed_fixture(args)
    mvolume = np.array([float(g["volume_mm3"]) for g in mgrains])
    mowner = np.repeat(np.arange(len(mgrains)), mfaces)
    export(args, mpack, "stl", "mixed.stl")
    mstl = meshio.read(os.path.join(args.work, "mixed.stl"))
    mtri = mstl.cells_dict["triangle"]
    check(len(mtri) == sum(mfaces), f"meshio stl mixed: {len(mtri)} triangles = the OBJ's {sum(mfaces)}")
    if len(mtri) == sum(mfaces):
        v = signed_volumes(mstl.points.astype(float), mtri, mowner, len(mgrains))
        check(np.allclose(v, mvolume, rtol=1e-5), "meshio stl mixed: each grain's volume = grains.csv (float32, 1e-5)")
    mobj = meshio.read(os.path.join(args.work, "mixed", "pack.obj"))
    motri = mobj.cells_dict["triangle"]
    if len(motri) == sum(mfaces):
        v = signed_volumes(mobj.points.astype(float), motri, mowner, len(mgrains))
        check(np.allclose(v, mvolume, rtol=1e-9), "meshio obj mixed: each grain's volume = grains.csv (1e-9)")
    else:
        check(False, f"meshio obj mixed: {len(motri)} triangles, the OBJ has {sum(mfaces)} faces")
    return 0


# ---- TetGen ----------------------------------------------------------------------------------

def consumer_tetgen(args):
    tetgen = shutil.which("tetgen")
    if tetgen is None:
        print("skipped: the tetgen program is not installed (apt-get install tetgen)")
        return SKIP
    pack, grains = pack_fixture(args)
    n = len(grains)
    export(args, pack, "poly", "plc.poly")
    poly = os.path.join(args.work, "plc.poly")
    r = subprocess.run([tetgen, "-d", poly], capture_output=True, text=True)
    check(r.returncode == 0 and "No faces are intersecting" in r.stdout,
          "tetgen -d: no intersecting facets in the exported .poly")
    r = subprocess.run([tetgen, "-pq1.414YAQ", poly], capture_output=True, text=True, timeout=1800)
    check(r.returncode == 0, f"tetgen -pq1.414YA meshes the exported .poly (exit {r.returncode}) {r.stderr[-500:]}")
    ele = os.path.join(args.work, "plc.1.ele")
    if r.returncode == 0 and os.path.exists(ele):
        with open(ele) as f:
            header = f.readline().split()
            regions = set()
            for line in f:
                parts = line.split()
                if parts and not parts[0].startswith("#"):
                    regions.add(int(float(parts[-1])))
        check(int(header[0]) > 0, f"tetgen: {header[0]} tetrahedra")
        check(regions == set(range(0, n + 1)), f"tetgen: {len(regions)} regions = pore + {n} grains")
    # mesh.json's steiner_points are the nodes TetGen added to the PLC it was given (pack.poly,
    # kept beside the mesh), also for a window, whose mesh the cut then changes: the program
    # meshing that pack.poly with mesh.json's switches adds as many.
    for name, extra in (("whole", []), ("window", ["--window", "0.8,2.2,0.6,2.0,0.8,2.2"])):
        d = os.path.join(args.work, "steiner_" + name)
        run([args.settle3d, "mesh", pack, "-o", d, *extra])
        with open(os.path.join(d, "mesh.json")) as f:
            mj = json.load(f)
        r = subprocess.run([tetgen, "-" + mj["tetgen_switches"], os.path.join(d, "pack.poly")],
                           capture_output=True, text=True, timeout=1800)
        plc_nodes, added = None, None
        with open(os.path.join(d, "pack.poly")) as f:
            plc_nodes = int(next(l for l in f if l.strip() and not l.startswith("#")).split()[0])
        if r.returncode == 0:
            with open(os.path.join(d, "pack.1.node")) as f:
                added = int(next(l for l in f if l.strip() and not l.startswith("#")).split()[0]) - plc_nodes
        check(added == mj["steiner_points"],
              f"{name} mesh: steiner_points {mj['steiner_points']} = nodes tetgen adds to pack.poly ({added})")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("consumer", choices=["vtk", "meshio", "tetgen"])
    p.add_argument("--settle3d", required=True)
    p.add_argument("--scenes", required=True)
    p.add_argument("--work", required=True)
    args = p.parse_args()
    # A fresh fixture each run: a pack left from an older binary would test that binary.
    shutil.rmtree(args.work, ignore_errors=True)
    code = {"vtk": consumer_vtk, "meshio": consumer_meshio, "tetgen": consumer_tetgen}[args.consumer](args)
    if code == SKIP:
        return SKIP
    print(f"{len(failures)} check(s) failed" if failures else "all checks hold")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
