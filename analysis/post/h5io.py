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
PROFILE_UNITS = {"y": "m (depth below the free surface)", "time": "s (end of the averaging interval)",
                 "time_start": "s (first sample averaged)", "time_end": "s (last sample averaged)", "vx": "m/s",
                 "solid_fraction": "1 (area fraction of unit-depth disks)", "count": "grains per bin"}
STAGE_SLOPE, STAGE_FLAT = 1, 2

# The exact states at the stops of a run, attributes of com.h5 (also samples of its
# series): <prefix>_step, _time [s], _x_com [m], _v_com [m/s], _ke [J/kg], with prefix
# ``switch`` (slope -> flat, slope+flat scenes only) and ``stop`` (end of the run).
STATE_FIELDS = {"step": "timestep", "time": "s", "x_com": "m", "v_com": "m/s", "ke": "J/kg"}
# Units of the other attributes written with the results (also stored in the file as
# the JSON attribute ``attribute_units``).
ATTRIBUTE_UNITS = {
    **{f"{p}_{k}": u for p in ("switch", "stop") for k, u in STATE_FIELDS.items()},
    "halt_check_s": "s (interval of the stop checks)",
    "acceleration_time_s": "s (T of Eq. 9 for the nominal h, theta and steady_rheology)",
    "steady_window_used_s": "s (window W of the steady stop, whole blocks)",
    "steady_block_s": "s (block of the steady stop)",
    "steady_window_start": "s (t_stop - W)",
    "steady_slope": "m/s^2 (least-squares slope of the block means of v_COM over W)",
    "steady_slope_se": "m/s^2 (its standard error from the block means)",
    "steady_v_mean": "m/s (mean v_COM over W)",
    "steady_drift": "1 (|slope| W / mean v_COM)",
    "window_start": "s (profiles: start of the averaging window)",
    "window_end": "s (profiles: end of the averaging window)",
}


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


def write_profiles(path, y, time, vx, solid_fraction, count, attrs: dict, time_start=None, time_end=None) -> None:
    """``profiles.h5``: ``vx[time, y]``, ``solid_fraction[time, y]`` on depth bins ``y``.

    Profile ``i`` is the average of the samples from ``time_start[i]`` to ``time_end[i]``
    (both = ``time`` for instantaneous snapshots, the default); the attribute
    ``average`` says which: ``snapshot`` or ``window`` (time averages over the
    blocks of the steady window).
    """
    shape = (len(time), len(y))
    for name, arr in (("vx", vx), ("solid_fraction", solid_fraction), ("count", count)):
        if np.shape(arr) != shape:
            raise ValueError(f"{name} has shape {np.shape(arr)}, expected (time, y) = {shape}")
    time = np.asarray(time, float)
    time_start = time if time_start is None else np.asarray(time_start, float)
    time_end = time if time_end is None else np.asarray(time_end, float)
    for name, arr in (("time_start", time_start), ("time_end", time_end)):
        if arr.shape != time.shape:
            raise ValueError(f"{name} has {arr.size} values, time has {time.size}")
    attrs = {"average": "snapshot", **attrs}
    write_datasets(
        path,
        {"y": y, "time": time, "time_start": time_start, "time_end": time_end, "vx": vx,
         "solid_fraction": solid_fraction, "count": count},
        PROFILE_UNITS,
        attrs,
    )


def read(path) -> tuple[dict[str, np.ndarray], dict]:
    """All datasets and the file attributes of a result file."""
    with h5py.File(path, "r") as f:
        data = {name: f[name][()] for name in f.keys()}
        attrs = {key: (v.decode() if isinstance(v, bytes) else v) for key, v in f.attrs.items()}
    return data, attrs


def _attributes_of(source) -> dict:
    if isinstance(source, dict):
        return source
    return read(source)[1]


def _state(attrs: dict, prefix: str, what: str) -> dict[str, float]:
    keys = [f"{prefix}_{k}" for k in STATE_FIELDS]
    missing = [k for k in keys if k not in attrs]
    if missing:
        raise KeyError(f"{attrs.get('scene', '?')}/{attrs.get('case', '?')}: no {what} in this file "
                       f"(attributes {missing} missing)")
    return {k: float(attrs[f"{prefix}_{k}"]) for k in STATE_FIELDS}


def switch_state(source) -> dict[str, float]:
    """The exact state of the COM at the slope -> flat switch (the exit from the slope).

    ``source``: a ``com.h5`` path or the attributes returned by :func:`read`.
    Returns ``{"step", "time" [s], "x_com" [m], "v_com" [m/s], "ke" [J/kg]}`` at the
    very step at which LAMMPS's distance stop fired (x_com >= H_com/sin(theta), checked
    every ``halt_check_s``), not the last output sample before it.  The same values are
    the last stage-1 sample of the series (``time`` equal to the last digit).  Raises
    KeyError for a run without a flat stage.
    """
    return _state(_attributes_of(source), "switch", "slope -> flat switch (slope-only scene?)")


def stop_state(source) -> dict[str, float]:
    """The exact state of the COM when the run stopped (same keys as :func:`switch_state`):
    at rest on the flat plane, steady, slope length reached (slope-only distance scenes)
    or the fixed duration.  The attribute ``stop_condition`` says which."""
    return _state(_attributes_of(source), "stop", "stop state")
