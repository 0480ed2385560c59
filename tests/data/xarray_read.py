"""Opens a run file's groups with xarray (engine h5netcdf) and checks that every array is
on its coordinates, with its CF attributes, and equal to what h5py reads.

    python3 tests/data/xarray_read.py RUN.h5

Prints one line per group and exits 0, or prints every problem and exits 1. Run by
tests/readers.rs.
"""

import sys

import h5py
import numpy as np
import xarray as xr

path = sys.argv[1]
problems = []

# the dimensions of each array, by group; the units the model's scalings give
DIMS = {
    "grid": {"r": ("r",), "z": ("z",), "r_faces": ("r_faces",), "z_faces": ("z_faces",)},
    "series": {
        name: ("time",)
        for name in [
            "time", "residual", "mass", "mean_flow_energy", "eye_r", "eye_z", "omega",
            "eta_contrast_z1", "eta_contrast_z3", "eta_contrast_z5",
            # the energy budget (format 4)
            "fluctuation_energy", "fluctuation_energy_rate", "base_input", "wall_loss",
            "collisional_dissipation", "viscous_heating", "pressure_work", "advection",
            "inertia_floor", "energy_imbalance",
        ]
    },
    "snapshots": {"time": ("time",), **{n: ("time", "z", "r") for n in ["eta", "T", "u_r", "u_z", "Kn"]}},
    "steady": {
        **{n: ("z", "r") for n in ["eta", "T", "P", "u_r", "u_z", "Kn"]},
        "u_r_faces": ("z", "r_faces"),
        "u_z_faces": ("z_faces", "r"),
    },
}
UNITS = {
    "r": "d", "z": "d", "r_faces": "d", "z_faces": "d", "time": "sqrt(d/g)", "eta": "1",
    "T": "m g d", "u_r": "sqrt(g d)", "u_z": "sqrt(g d)", "Kn": "1", "omega": "sqrt(g/d)",
    "eye_r": "d", "mass": "1", "fluctuation_energy": "m g d", "base_input": "m g d sqrt(g/d)",
    "energy_imbalance": "m g d sqrt(g/d)",
}

with h5py.File(path, "r") as f:
    for group, dims in DIMS.items():
        ds = xr.open_dataset(path, group=group, engine="h5netcdf")
        names = set(ds.variables)
        expected = set(dims) | {d for ds_dims in dims.values() for d in ds_dims}
        if names != expected:
            problems.append(f"{group}: variables {sorted(names)}, expected {sorted(expected)}")
        for name, want in dims.items():
            if name not in ds.variables:
                continue
            v = ds[name]
            if v.dims != want:
                problems.append(f"{group}/{name}: dimensions {v.dims}, expected {want}")
            for d in v.dims:
                if d not in ds.coords:
                    problems.append(f"{group}/{name}: {d} is not a coordinate")
            stored = f[group][name][:]
            if not np.array_equal(v.values, stored):
                problems.append(f"{group}/{name}: values differ from h5py's")
            for attr in ["units", "long_name"]:
                if not v.attrs.get(attr):
                    problems.append(f"{group}/{name}: no {attr}")
            if name in UNITS and v.attrs.get("units") != UNITS[name]:
                problems.append(f"{group}/{name}: units {v.attrs.get('units')!r}, expected {UNITS[name]!r}")
        for coord in ["r", "z", "r_faces", "z_faces"]:
            if coord in ds.coords and not np.array_equal(ds[coord].values, f["grid"][coord][:]):
                problems.append(f"{group}: coordinate {coord} is not /grid/{coord}")
        print(f"{group}: {dict(ds.sizes)}, {len(ds.data_vars)} arrays on {sorted(ds.coords)}")
        ds.close()

for p in problems:
    print("PROBLEM:", p)
sys.exit(1 if problems else 0)
