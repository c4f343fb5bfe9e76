"""Readers of LAMMPS's own text output: fix ave/time, fix ave/chunk, log files."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np


def read_ave_time(path) -> dict[str, np.ndarray]:
    """Columns of a ``fix ave/time ... file`` output, keyed by their header names.

    The header line is ``# TimeStep v_t v_x_com ...``; names lose their ``v_``,
    ``c_`` or ``f_`` prefix (``v_x_com`` -> ``x_com``).
    """
    names = None
    with open(path) as fh:
        for line in fh:
            if line.startswith("#"):
                fields = line[1:].split()
                if fields and fields[0] == "TimeStep":
                    names = fields
            else:
                break
    if names is None:
        raise ValueError(f"{path}: no '# TimeStep ...' header: not a fix ave/time file")
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[0] == 0:
        data = np.empty((0, len(names)))
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} columns but header names {len(names)}")
    return {re.sub(r"^[vcf]_", "", n): data[:, i] for i, n in enumerate(names)}


def read_ave_chunk(path) -> tuple[np.ndarray, list[str], np.ndarray]:
    """A ``fix ave/chunk ... file`` output as (timesteps, column names, values).

    Returns ``steps[n_t]``, the per-chunk column names (``Chunk``, ``Coord1``,
    ``Ncount``, then the values) and ``values[n_t, n_chunk, n_col]``.  The number
    of chunks must be constant (``nchunk once`` in the deck).
    """
    steps: list[int] = []
    blocks: list[np.ndarray] = []
    with open(path) as fh:
        header = [fh.readline() for _ in range(3)]
        names = header[2][1:].split()
        lines = iter(fh)
        for line in lines:
            if not line.strip():
                continue
            step, n_chunk = (int(x) for x in line.split()[:2])
            rows = []
            for _ in range(n_chunk):
                row = next(lines, None)
                if row is None:  # block cut short by an interrupted run: drop it
                    break
                rows.append([float(x) for x in row.split()])
            if len(rows) == n_chunk:
                steps.append(step)
                blocks.append(np.array(rows).reshape(n_chunk, -1))
    if not names or names[0] != "Chunk":
        raise ValueError(f"{path}: not a fix ave/chunk file (third header line {header[2]!r})")
    if len({b.shape for b in blocks}) > 1:
        raise ValueError(f"{path}: the number of chunks changed during the run")
    values = np.stack(blocks) if blocks else np.empty((0, 0, len(names)))
    return np.array(steps, dtype=np.int64), names, values


_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_VERSION = re.compile(r"^LAMMPS \((.+)\)")
_GRID = re.compile(r"(\d+) by (\d+) by (\d+) MPI processor grid")
_TASKS = re.compile(r"with (\d+) MPI tasks x (\d+) OpenMP threads")


def read_log(path) -> dict:
    """Facts of a LAMMPS log: version, MPI ranks, loop times, errors, our markers."""
    text = Path(path).read_text(errors="replace")
    info: dict = {"version": None, "ranks": None, "loop_s": 0.0, "steps": 0, "atoms": None,
                  "errors": [], "markers": []}
    for line in text.splitlines():
        if m := _VERSION.match(line):
            info["version"] = info["version"] or m.group(1)
        elif m := _LOOP.match(line):
            info["loop_s"] += float(m.group(1))
            info["ranks"] = info["ranks"] or int(m.group(2))
            info["steps"] += int(m.group(3))
            info["atoms"] = int(m.group(4))
        elif line.startswith("ERROR") or "LONGRUNOUT ERROR" in line:
            info["errors"].append(line.strip())
        elif line.startswith("LONGRUNOUT "):
            info["markers"].append(line.strip())
        if m := _GRID.search(line):
            info["grid"] = tuple(int(g) for g in m.groups())
        if m := _TASKS.search(line):  # "Loop time ... on N procs" counts MPI x OpenMP
            info["ranks"], info["omp_threads"] = int(m.group(1)), int(m.group(2))
    return info


def marker(info: dict, name: str) -> dict[str, float]:
    """Values of the last ``LONGRUNOUT <name> key value ...`` line printed by a deck."""
    for line in reversed(info["markers"]):
        fields = line.split()
        if len(fields) >= 2 and fields[1] == name:
            rest = fields[2:]
            return {rest[i]: float(rest[i + 1]) for i in range(0, len(rest) - 1, 2)}
    raise KeyError(f"no 'LONGRUNOUT {name}' line in the log")
