"""Threshold outcomes (each run's ``outcome.json``) gathered into one table, one row per run."""
from __future__ import annotations

import csv
import json
import os
from pathlib import Path

# columns of cases.csv, in order (every one is a key of outcome.json)
CASE_COLUMNS = ("scene", "case", "protocol", "theta", "h_d", "seed", "width_d", "fidelity", "theta_prep", "outcome",
                "flowing", "h_measured_d", "nu_bulk", "t_test_s", "t_test_tau", "v_com_end", "v_rms_window",
                "v_com_max", "tau_s", "v_flow", "v_stop", "prep_tau", "t_max_tau", "window_tau", "onset_min_tau",
                "loop_s", "max_overlap_d")


def read_outcomes(paths) -> list[dict]:
    """The rows of every ``outcome.json`` in ``paths``; a file without a column is an error naming it."""
    rows = []
    for path in paths:
        row = json.loads(Path(path).read_text())
        missing = [c for c in CASE_COLUMNS if c not in row]
        if missing:
            raise KeyError(f"{path}: no {missing[0]!r} (written by another version of analysis.dem.threshold?)")
        rows.append({c: row[c] for c in CASE_COLUMNS})
    return rows


def _fmt(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def write_csv(rows: list[dict], path, columns=None) -> None:
    """``rows`` as CSV (floats to 6 significant digits), written atomically."""
    path = Path(path)
    columns = list(columns or (rows[0].keys() if rows else CASE_COLUMNS))
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row.get(k, "")) for k in columns})
    os.replace(tmp, path)
