"""CSV and Markdown tables of dict rows (the science tables under ``results/tables``)."""
from __future__ import annotations

import csv
import math


def _fmt(x, floatfmt="{:.4g}"):
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "nan" if not math.isfinite(x) else floatfmt.format(x)
    return "" if x is None else str(x)


def write_table(rows: list[dict], csv_path=None, md_path=None, floatfmt="{:.4g}", notes=None, columns=None) -> None:
    """Write dict rows as CSV and/or a GitHub Markdown table.

    ``columns``: the column order (default: the keys of the first row).  ``notes``: lines
    written above the Markdown table (definitions, what the ensemble resolves, aims); the CSV
    holds the rows only, so that any CSV reader takes it.  NaN is written ``nan``, never 0.
    """
    if not rows:
        rows = [{"note": "no cases"}]
    keys = list(columns) if columns is not None else list(rows[0])
    if csv_path is not None:
        with open(csv_path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: _fmt(r.get(k), floatfmt) for k in keys})
    if md_path is not None:
        lines = [f"{n}  " if not n.startswith(("#", "-", "|")) else n for n in (notes or [])]
        if lines:
            lines.append("")
        lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        lines += ["| " + " | ".join(_fmt(r.get(k), floatfmt) for k in keys) + " |" for r in rows]
        with open(md_path, "w") as fh:
            fh.write("\n".join(lines) + "\n")
