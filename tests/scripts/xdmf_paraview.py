# Run by pvbatch: opens an .xmf with XDMFReader, Xdmf3ReaderS and Xdmf3ReaderT and checks every
# time step against the values h5py read from the HDF5 file (expected.json): the time values,
# one point and one vertex cell per grain, points inside the box, and position, velocity, omega
# and id equal to the file's, value for value. Then a self-check: a hyperslab form of the same
# XML (the form chute wrote before) must fail the Xdmf3 readers, so this check can fail.
import json
import os
import sys

import numpy as np
from paraview import servermanager as sm
from paraview.simple import Delete, XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT
from paraview.vtk.util.numpy_support import vtk_to_numpy

xmf, expected_path = sys.argv[1], sys.argv[2]
exp = json.load(open(expected_path))
S, N = len(exp["time"]), exp["grains"]
L, W = exp["box"]
margin = exp["skin"]  # x is wrapped at list rebuilds only: a grain drifts < skin/2 past a seam


def open_reader(kind, path):
    if kind == "XDMFReader":
        return XDMFReader(FileNames=[path])
    return {"Xdmf3ReaderS": Xdmf3ReaderS, "Xdmf3ReaderT": Xdmf3ReaderT}[kind](FileName=[path])


def leaf(d):
    while d is not None and d.IsA("vtkMultiBlockDataSet"):
        d = d.GetBlock(0) if d.GetNumberOfBlocks() else None
    return d


def check(kind, path):
    """The reasons `path` does not read right with `kind` (empty: it does)."""
    bad = []
    r = open_reader(kind, path)
    r.UpdatePipelineInformation()
    times = list(r.TimestepValues or [])
    if len(times) != S or not np.allclose(times, exp["time"], rtol=0, atol=1e-12):
        bad.append(f"time steps {times}, the file has {exp['time']}")
        times = exp["time"] if len(times) != S else times
    for k, t in enumerate(times):
        r.UpdatePipeline(t)
        d = leaf(sm.Fetch(r))
        n = d.GetNumberOfPoints() if d is not None else 0
        if n != N:
            bad.append(f"t = {t}: {n} points, wanted {N}")
            continue
        if d.GetNumberOfCells() != N:
            bad.append(f"t = {t}: {d.GetNumberOfCells()} cells, wanted {N} (one vertex a grain)")
        x0, x1, y0, y1, z0, z1 = d.GetBounds()
        if not (-margin <= x0 and x1 <= L + margin and 0 <= y0 and y1 <= W and 0 <= z0):
            bad.append(f"t = {t}: bounds {d.GetBounds()} outside the box L = {L}, W = {W}")
        got = {"position": vtk_to_numpy(d.GetPoints().GetData())}
        pd = d.GetPointData()
        for name in ("velocity", "omega", "id"):
            a = pd.GetArray(name)
            if a is None:
                bad.append(f"t = {t}: no point array '{name}'")
                continue
            got[name] = vtk_to_numpy(a)
        for name, v in got.items():
            want = np.asarray(exp[name][k])
            if v.reshape(want.shape).tolist() != want.tolist():
                i = int(np.argmax(np.abs(v.reshape(want.shape) - want).reshape(N, -1).max(axis=1)))
                bad.append(f"t = {t}: {name} differs from the HDF5 file (row {i}: "
                           f"{v.reshape(want.shape)[i]} vs {want[i]})")
    Delete(r)
    return bad


fail = 0
for kind in ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT"):
    bad = check(kind, xmf)
    print(("ok  " if not bad else "FAIL") + f" {kind}: {S} time steps, {N} grains")
    for b in bad[:10]:
        print("     " + b)
    fail |= bool(bad)

# Self-check: the old hyperslab form of the same data must fail with the Xdmf3 readers.
h5 = os.path.basename(xmf)[:-4] + ".h5"
grids = []
for k, t in enumerate(exp["time"]):
    def slab(path, comps, nt):
        dims = f"{N} 3" if comps == 3 else f"{N}"
        sel = f"{k} 0 0 1 1 1 1 {N} 3" if comps == 3 else f"{k} 0 1 1 1 {N}"
        rank = 3 if comps == 3 else 2
        return (f'<DataItem ItemType="HyperSlab" Dimensions="{dims}" Type="HyperSlab">'
                f'<DataItem Dimensions="3 {rank}" Format="XML">{sel}</DataItem>'
                f'<DataItem Dimensions="{S} {dims}" NumberType="{nt}" Precision="8" Format="HDF">'
                f'{h5}:/particles/all/{path}/value</DataItem></DataItem>')
    grids.append(f'<Grid Name="s{k}" GridType="Uniform"><Time Value="{t!r}"/>'
                 f'<Topology TopologyType="Polyvertex" NumberOfElements="{N}"/>'
                 f'<Geometry GeometryType="XYZ">{slab("position", 3, "Float")}</Geometry>'
                 + "".join(f'<Attribute Name="{a}" AttributeType="Vector" Center="Node">'
                           f'{slab(a, 3, "Float")}</Attribute>' for a in ("velocity", "omega"))
                 + f'<Attribute Name="id" AttributeType="Scalar" Center="Node">'
                   f'{slab("id", 1, "Int")}</Attribute></Grid>')
old = os.path.join(os.path.dirname(xmf), "hyperslab.xmf")
with open(old, "w") as f:
    f.write('<?xml version="1.0" ?><Xdmf Version="3.0"><Domain><Grid Name="p" '
            'GridType="Collection" CollectionType="Temporal">' + "".join(grids)
            + "</Grid></Domain></Xdmf>\n")
for kind in ("Xdmf3ReaderS", "Xdmf3ReaderT"):
    if not check(kind, old):
        print(f"FAIL self-check: {kind} reads the hyperslab form, so this test cannot tell")
        fail = 1
    else:
        print(f"ok   self-check: {kind} refuses the hyperslab form")
sys.exit(fail)
