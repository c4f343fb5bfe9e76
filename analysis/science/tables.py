"""CSV and Markdown tables of dict rows (the science tables under ``results/tables``).

Every file is written to a temporary file beside it and renamed into place, so that a failed
or interrupted writer never leaves a truncated table behind (``analysis.post.atomic``)."""
from __future__ import annotations

import csv
import math
from pathlib import Path

from analysis.post.atomic import atomic_path

MD_MAX_COLUMNS = 10


def _fmt(x, floatfmt="{:.4g}"):
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "nan" if not math.isfinite(x) else floatfmt.format(x)
    return "" if x is None else str(x)


def strict_json(obj):
    """``obj`` ready for strict JSON (``json.dumps(..., allow_nan=False)``): every NaN or infinite float
    becomes None (null), numpy scalars Python numbers, tuples lists; dicts and lists recursively."""
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if getattr(obj, "ndim", None) == 0 and hasattr(obj, "item"):  # a numpy scalar
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def plus_minus(value, half, fmt="{:.3g}", half_fmt="{:.2g}") -> str:
    """'value ± half' for a reader's table ('value (not resolved)' when half is NaN, 'nan' for a NaN value)."""
    if value is None or not math.isfinite(float(value)):
        return "nan"
    v = fmt.format(float(value))
    if half is None or not math.isfinite(float(half)):
        return f"{v} (not resolved)"
    return f"{v} ± {half_fmt.format(float(half))}"


def write_table(rows: list[dict], csv_path=None, md_path=None, floatfmt="{:.4g}", notes=None, columns=None,
                md_columns=None, md_rows=None) -> None:
    """Write dict rows as CSV and/or a GitHub Markdown table.

    ``columns``: the column order (default: the keys of the first row).  ``md_columns``: the columns
    of the Markdown table (a reader's few, at most ``MD_MAX_COLUMNS``; default: all), the CSV keeps
    every column and the Markdown notes say so.  ``md_rows``: the rows of the Markdown table when they
    differ from the CSV's (e.g. 'mean ± interval' text columns, ``plus_minus``).  ``notes``: lines
    written above the Markdown table (definitions, what the ensemble resolves, aims); the CSV
    holds the rows only, so that any CSV reader takes it.  NaN is written ``nan``, never 0.
    """
    if not rows:
        rows = [{"note": "no cases"}]
    keys = list(columns) if columns is not None else list(rows[0])
    if csv_path is not None:
        with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: _fmt(r.get(k), floatfmt) for k in keys})
    if md_path is not None:
        notes = list(notes or [])
        n_csv = len(keys)
        if md_rows is not None:
            rows = md_rows or [{"note": "no cases"}]
            keys = list(rows[0])
        if md_columns is not None:
            keys = [k for k in md_columns if k in keys or any(k in r for r in rows)]
        if len(keys) > MD_MAX_COLUMNS and (md_columns is not None or md_rows is not None):
            raise ValueError(f"{len(keys)} Markdown columns, at most {MD_MAX_COLUMNS}: {keys}")
        if csv_path is not None and (md_columns is not None or md_rows is not None):
            notes.append(f"Columns shown: {len(keys)} ({n_csv} in the CSV); every column is in "
                         f"`{Path(csv_path).name}`.")
        lines = [f"{n}  " if not n.startswith(("#", "-", "|")) else n for n in notes]
        if lines:
            lines.append("")
        lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        lines += ["| " + " | ".join(_fmt(r.get(k), floatfmt) for k in keys) + " |" for r in rows]
        with atomic_path(md_path) as tmp, open(tmp, "w") as fh:
            fh.write("\n".join(lines) + "\n")
