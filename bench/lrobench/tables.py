"""Writing summary files atomically, and the facts every summary carries (machine, date)."""
from __future__ import annotations

import csv
import datetime as dt
import io
import json
import math
import os
import platform
from functools import lru_cache
from pathlib import Path


def now_utc() -> str:
    """Date and time of a measurement, UTC, to the second (ISO 8601)."""
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


@lru_cache(maxsize=1)
def cpu_model() -> str:
    """CPU model from /proc/cpuinfo (``model name``), or the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


@lru_cache(maxsize=1)
def lammps_version() -> str:
    """Version string of the LAMMPS the project runs (``lmp -h``)."""
    import subprocess

    from analysis.dem.lammps_runtime import lmp_executable

    out = subprocess.run([lmp_executable(), "-h"], capture_output=True, text=True).stdout
    for line in out.splitlines():
        if line.startswith("Large-scale Atomic/Molecular Massively Parallel Simulator"):
            return line.split(" - ", 1)[1].strip()  # "22 Jul 2025 - Update 4"
    return "unknown"


@lru_cache(maxsize=1)
def is_virtual_machine() -> bool:
    """True when /proc/cpuinfo lists the ``hypervisor`` flag (a virtual machine)."""
    try:
        return any(line.startswith("flags") and " hypervisor" in line
                   for line in Path("/proc/cpuinfo").read_text().splitlines())
    except OSError:
        return False


def machine() -> str:
    """One line naming the machine: CPU model, number of cores, VM or not, OS."""
    vm = " (virtual machine)" if is_virtual_machine() else ""
    return f"{cpu_model()}, {os.cpu_count()} cores{vm}, {platform.system()} {platform.release()}"


def _atomic_write(path, text: str) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_text(path, text: str) -> None:
    """Write ``text`` atomically (temporary name, then rename)."""
    _atomic_write(path, text)


def _clean(value):
    """JSON-safe value: NaN/inf -> None, numpy scalars -> Python."""
    if hasattr(value, "item") and not isinstance(value, (list, dict, str)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def write_json(path, payload: dict) -> None:
    """Write ``payload`` as indented JSON atomically (NaN written as null)."""
    _atomic_write(path, json.dumps(_clean(payload), indent=1, sort_keys=False) + "\n")


def fmt(value, digits: int = 6) -> str:
    """A CSV cell: floats to ``digits`` significant digits, None/NaN empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float):
        return "" if not math.isfinite(value) else f"{value:.{digits}g}"
    return str(value)


def write_csv(path, rows: list[dict], columns: list[str] | None = None) -> None:
    """Write ``rows`` (dicts) as CSV atomically; columns default to the first row's keys."""
    if not rows:
        raise ValueError(f"{path}: no rows to write")
    columns = columns or list(rows[0])
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: fmt(r.get(k)) for k in columns})
    _atomic_write(path, buf.getvalue())


def read_csv(path) -> list[dict]:
    """Rows of a CSV file as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def num(text) -> float:
    """A CSV cell as a float (empty -> NaN)."""
    return float(text) if text not in ("", None) else math.nan


def mean_se(values) -> tuple[float, float]:
    """Mean and its standard error (std with ddof = 1 over sqrt(n)); SE NaN for one value."""
    import numpy as np

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return math.nan, math.nan
    if v.size == 1:
        return float(v[0]), math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))
