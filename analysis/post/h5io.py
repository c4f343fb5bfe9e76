"""Self-describing HDF5 results: ``com.h5`` and ``profiles.h5``.

Every dataset carries a ``units`` attribute; the file carries every case
parameter as attributes, so a reader never needs the config.  Files are
written to a temporary name in the same folder and renamed into place: an
interrupted write leaves no half-written result.
"""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

COM_UNITS = {"time": "s", "x_com": "m", "v_com": "m/s", "ke": "J/kg", "stage": "1 = slope, 2 = flat"}
PROFILE_UNITS = {"y": "m (depth below the free surface)", "time": "s", "vx": "m/s",
                 "solid_fraction": "1 (area fraction of unit-depth disks)", "count": "grains per bin"}
STAGE_SLOPE, STAGE_FLAT = 1, 2


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success only."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _attrs(obj, attrs: dict) -> None:
    for key, value in attrs.items():
        obj.attrs[key] = "none" if value is None else value


def write_datasets(path, datasets: dict[str, np.ndarray], units: dict[str, str], attrs: dict) -> None:
    """Write ``datasets`` (each with its ``units``) and file ``attrs`` atomically."""
    missing = set(datasets) - set(units)
    if missing:
        raise ValueError(f"no units given for datasets {sorted(missing)}")
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _attrs(f, attrs)
            for name, data in datasets.items():
                f.create_dataset(name, data=np.asarray(data))
                f[name].attrs["units"] = units[name]


def write_com(path, time, x_com, v_com, ke, stage, attrs: dict) -> None:
    """``com.h5``: COM series on the slope (stage 1) and flat plane (stage 2)."""
    n = len(time)
    for name, arr in (("x_com", x_com), ("v_com", v_com), ("ke", ke), ("stage", stage)):
        if len(arr) != n:
            raise ValueError(f"{name} has {len(arr)} samples, time has {n}")
    write_datasets(
        path,
        {"time": np.asarray(time, float), "x_com": np.asarray(x_com, float),
         "v_com": np.asarray(v_com, float), "ke": np.asarray(ke, float),
         "stage": np.asarray(stage, np.int8)},
        COM_UNITS,
        attrs,
    )


def write_profiles(path, y, time, vx, solid_fraction, count, attrs: dict) -> None:
    """``profiles.h5``: ``vx[time, y]``, ``solid_fraction[time, y]`` on depth bins ``y``."""
    shape = (len(time), len(y))
    for name, arr in (("vx", vx), ("solid_fraction", solid_fraction), ("count", count)):
        if np.shape(arr) != shape:
            raise ValueError(f"{name} has shape {np.shape(arr)}, expected (time, y) = {shape}")
    write_datasets(
        path,
        {"y": y, "time": time, "vx": vx, "solid_fraction": solid_fraction, "count": count},
        PROFILE_UNITS,
        attrs,
    )


def read(path) -> tuple[dict[str, np.ndarray], dict]:
    """All datasets and the file attributes of a result file."""
    with h5py.File(path, "r") as f:
        data = {name: f[name][()] for name in f.keys()}
        attrs = {key: (v.decode() if isinstance(v, bytes) else v) for key, v in f.attrs.items()}
    return data, attrs
