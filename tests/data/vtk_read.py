"""Reads a run's XDMF index with VTK's vtkXdmfReader (ParaView's "Xdmf Reader") and
compares every array with the HDF5 file read by h5py: the first, a middle and the last
snapshot, and /steady. Every value must be exactly equal.

    python3 tests/data/vtk_read.py RUN.xdmf RUN.h5

Prints one line per grid checked and exits 0, or prints every difference and exits 1.
Run by tests/readers.rs.
"""

import sys

import h5py
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

xdmf, h5 = sys.argv[1], sys.argv[2]
problems = []


def check(what, got, want):
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape:
        problems.append(f"{what}: {got.shape[0] if got.ndim else got} values, expected {want.shape}")
    elif not np.array_equal(got, want):
        problems.append(f"{what}: differs at {np.flatnonzero(got != want)[:5]} (of {got.size})")


def blocks(data):
    """The named blocks of the reader's output (a multiblock data set)."""
    out = {}
    for i in range(data.GetNumberOfBlocks()):
        name = data.GetMetaData(i).Get(vtk.vtkCompositeDataSet.NAME())
        out[name] = data.GetBlock(i)
    return out


def compare_grid(what, grid, fields, velocity):
    """The grid's geometry and its cell arrays against the HDF5 arrays `fields` (name ->
    array [z, r]) and the vector `velocity` (u_r, u_z)."""
    check(f"{what}: nodes (r, z, 1)", grid.GetDimensions(), (nr + 1, nz + 1, 1))
    check(f"{what}: r of the nodes", vtk_to_numpy(grid.GetXCoordinates()), f["grid/r_faces"][:])
    check(f"{what}: z of the nodes", vtk_to_numpy(grid.GetYCoordinates()), f["grid/z_faces"][:])
    cells = grid.GetCellData()
    names = {cells.GetArrayName(i) for i in range(cells.GetNumberOfArrays())}
    check(f"{what}: arrays", sorted(names), sorted(set(fields) | {"u"}))
    for name, want in fields.items():
        array = cells.GetArray(name)
        if array is None:
            continue
        check(f"{what}: {name}", vtk_to_numpy(array), want.ravel())
    u = cells.GetVectors()
    if u is None or u.GetName() != "u":
        problems.append(f"{what}: the vector u is not the grid's vectors")
        return
    u = vtk_to_numpy(u)
    ur, uz = velocity
    check(f"{what}: u (u_r, u_z, 0)", u, np.stack([ur.ravel(), uz.ravel(), np.zeros(ur.size)], axis=1))
    if np.signbit(u[:, 2]).any():
        problems.append(f"{what}: u's third component has negative zeros")


with h5py.File(h5, "r") as f:
    nz, nr = f["grid/z"].shape[0], f["grid/r"].shape[0]
    times = f["snapshots/time"][:]
    snapshot_fields = [n for n, d in f["snapshots"].items() if d.ndim == 3]

    reader = vtk.vtkXdmfReader()
    reader.SetFileName(xdmf)
    reader.UpdateInformation()
    steps = reader.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    check("time steps", np.array(steps or []), times)

    for k in sorted({0, len(times) // 2, len(times) - 1}):
        reader.UpdateTimeStep(times[k])
        grid = blocks(reader.GetOutputDataObject(0))["snapshots"]
        fields = {n: f["snapshots"][n][k] for n in snapshot_fields}
        compare_grid(f"snapshot {k} (t = {times[k]:g})", grid, fields, (fields["u_r"], fields["u_z"]))
        print(f"snapshot {k} of {len(times)}: {len(fields) + 1} arrays")

    grid = blocks(reader.GetOutputDataObject(0))["steady"]
    steady = {n: d[:] for n, d in f["steady"].items() if d.shape == (nz, nr)}
    compare_grid("steady", grid, steady, (steady["u_r"], steady["u_z"]))
    print(f"steady: {len(steady) + 1} arrays")

for p in problems:
    print("DIFFERENT:", p)
sys.exit(1 if problems else 0)
