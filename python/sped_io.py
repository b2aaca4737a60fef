"""Read sped's output into numpy and pandas.

One file, no dependency beyond numpy and pandas (h5py for HDF5 series):

- ``read_snapshot(path)``: a CSV or VTU snapshot as a ``pandas.DataFrame``,
  one row per particle, with the CSV's column names (``x, y, z, vx, …``,
  tensors as ``s_xx, s_yy, s_zz, s_xy, s_xz, s_yz``); ``df.attrs["time_s"]``
  is the simulated time and ``df.attrs["units"]`` maps columns to SI units
  where the file says them.
- ``read_series(path)``: every frame of a ``.pvd`` (VTU) or ``.xmf`` (HDF5)
  series as one DataFrame with a ``time_s`` column, or ``frames=True`` for a
  list of ``(time_s, DataFrame)``.
- ``read_timeseries(path)``: a time-series CSV (the energy budget, a
  sweep's results) as a DataFrame; their columns carry their units in their
  names (``time_s``, ``kinetic_J``, …).

The formats are described in docs/output.md.
"""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd

__all__ = ["read_snapshot", "read_series", "read_timeseries", "metadata_path"]

# The column names of a tensor's components, in the CSV's order, and the
# order ParaView's VTU arrays hold them in (xx yy zz xy yz xz).
_TENSOR_CSV = ("xx", "yy", "zz", "xy", "xz", "yz")
_TENSOR_VTU = ("xx", "yy", "zz", "xy", "yz", "xz")
# The columns the CSV writes as integers (counts, ids, kinds; an analysis's
# clump and body flags).
_INTEGER_COLUMNS = ("material", "kind", "id", "active_flaws", "flaws", "clump", "remnant_body")
# The store's vectors and tensors as the CSV names their components.
_VECTOR_COLUMNS = {"velocity": ("vx", "vy", "vz")}
_TENSOR_PREFIX = {"deviatoric_stress": "s"}


def metadata_path(csv_path: str | os.PathLike) -> str:
    """The sidecar JSON of a CSV snapshot (``snapshot_00010.csv`` →
    ``snapshot_00010.json``)."""
    root, _ = os.path.splitext(os.fspath(csv_path))
    return root + ".json"


def _read_csv(path: str) -> pd.DataFrame:
    with open(path, encoding="utf-8") as f:
        first = f.readline()
    time, units = None, {}
    if first.startswith("# time = "):
        # A snapshot of an earlier sped: the time in a comment line.
        time = float(first[len("# time = "):])
        df = pd.read_csv(path, skiprows=1)
    else:
        df = pd.read_csv(path)
        meta = metadata_path(path)
        if os.path.exists(meta):
            with open(meta, encoding="utf-8") as f:
                m = json.load(f)
            if [c["name"] for c in m.get("columns", [])] != list(df.columns):
                raise ValueError(f"{meta}: its columns are not those of {path} (a sidecar of another file)")
            time = m.get("time_s")
            units = {c["name"]: c["unit"] for c in m.get("columns", []) if c.get("unit")}
    df.attrs["time_s"] = time
    df.attrs["units"] = units
    return df


def _counts_as_integers(df: pd.DataFrame) -> pd.DataFrame:
    """Counts, ids and kinds as integers, as the CSV writes them (VTU and
    HDF5 hold every array as floats), where every value is whole."""
    for name in _INTEGER_COLUMNS:
        if name in df and np.all(np.isfinite(df[name])) and np.all(df[name] == np.round(df[name])):
            df[name] = df[name].astype(np.int64)
    return df


def _vtu_arrays(path: str):
    """The time, the points and the point-data arrays of an ASCII VTU."""
    root = ET.parse(path).getroot()
    grid = root.find("UnstructuredGrid")
    if grid is None:
        raise ValueError(f"{path}: not an unstructured-grid VTU")
    time = None
    for a in grid.iterfind("FieldData/DataArray"):
        if a.get("Name") == "TimeValue":
            time = float(a.text.split()[0])
    piece = grid.find("Piece")
    n = int(piece.get("NumberOfPoints"))
    points = np.array(piece.find("Points/DataArray").text.split(), dtype=float).reshape(n, 3)
    arrays = []
    for a in piece.iterfind("PointData/DataArray"):
        k = int(a.get("NumberOfComponents", "1"))
        values = np.array(a.text.split(), dtype=float).reshape(n, k) if n else np.zeros((0, k))
        arrays.append((a.get("Name"), values))
    return time, points, arrays


def _read_vtu(path: str) -> pd.DataFrame:
    time, points, arrays = _vtu_arrays(path)
    columns = {"x": points[:, 0], "y": points[:, 1], "z": points[:, 2]}
    for name, v in arrays:
        if v.shape[1] == 1:
            columns[name] = v[:, 0]
        elif v.shape[1] == 3:
            names = _VECTOR_COLUMNS.get(name, tuple(f"{name}_{c}" for c in "xyz"))
            for c, col in zip(names, v.T):
                columns[c] = col
        elif v.shape[1] == 6:
            prefix = _TENSOR_PREFIX.get(name, name)
            by_part = dict(zip(_TENSOR_VTU, v.T))
            for part in _TENSOR_CSV:
                columns[f"{prefix}_{part}"] = by_part[part]
        else:
            raise ValueError(f"{path}: array {name} has {v.shape[1]} components")
    df = _counts_as_integers(pd.DataFrame(columns))
    df.attrs["time_s"] = time
    df.attrs["units"] = {}
    return df


def read_snapshot(path: str | os.PathLike) -> pd.DataFrame:
    """One snapshot (``.csv`` or ``.vtu``) as a DataFrame (see the module
    documentation)."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".csv":
        return _read_csv(path)
    if ext == ".vtu":
        return _read_vtu(path)
    if ext == ".h5":
        raise ValueError(f"{path}: read an HDF5 snapshot through its series (.xmf) with read_series")
    raise ValueError(f"{path}: not a snapshot sped writes (.csv, .vtu)")


def _pvd_frames(path: str):
    root = ET.parse(path).getroot()
    base = os.path.dirname(path)
    for d in root.iterfind("Collection/DataSet"):
        yield float(d.get("timestep")), _read_vtu(os.path.join(base, d.get("file")))


def _xmf_frames(path: str):
    try:
        import h5py
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("reading an HDF5 series needs h5py (pip install h5py)") from e
    root = ET.parse(path).getroot()
    base = os.path.dirname(path)
    for grid in root.iter("Grid"):
        t = grid.find("Time")
        if t is None:
            continue
        time = float(t.get("Value"))
        columns = {}
        for item in grid.iter("DataItem"):
            ref = item.text.strip()
            if ":" not in ref:
                continue
            file, dataset = ref.split(":", 1)
            with h5py.File(os.path.join(base, file), "r") as h:
                columns[dataset.strip("/")] = np.asarray(h[dataset])
        frame = {}
        for name, v in columns.items():
            if v.ndim == 1:
                frame[name] = v
            elif v.shape[1] == 3:
                names = ("x", "y", "z") if name == "position" else _VECTOR_COLUMNS.get(name)
                for c, col in zip(names or tuple(f"{name}_{c}" for c in "xyz"), v.T):
                    frame[c] = col
            else:
                raise ValueError(f"{path}: dataset {name} has {v.shape[1]} components")
        yield time, _counts_as_integers(pd.DataFrame(frame))


def read_series(path: str | os.PathLike, frames: bool = False):
    """Every frame of a series (``.pvd`` or ``.xmf``): one DataFrame with a
    ``time_s`` column first, or with ``frames=True`` a list of
    ``(time_s, DataFrame)``."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".pvd":
        items = list(_pvd_frames(path))
    elif ext in (".xmf", ".xdmf"):
        items = list(_xmf_frames(path))
    else:
        raise ValueError(f"{path}: not a series sped writes (.pvd, .xmf)")
    if frames:
        return items
    if not items:
        return pd.DataFrame({"time_s": []})
    return pd.concat([df.assign(time_s=t)[["time_s", *df.columns]] for t, df in items], ignore_index=True)


def read_timeseries(path: str | os.PathLike) -> pd.DataFrame:
    """A time-series CSV sped writes (energy budget, sweep results)."""
    return pd.read_csv(os.fspath(path))
