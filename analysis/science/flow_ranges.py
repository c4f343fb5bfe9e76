"""The range of inertial number I each flow of the figures visits, for the plane-shear mu(I) figure.

From tracked files of the paper's run (no HDF5 needed):

* **steady incline flows** (the calibration): the depth-resolved bulk I of every steady case,
  ``I_bulk_min`` to ``I_bulk_max`` of ``docs/paper/rheology.json`` ``cases``;
* **Figure 3 plateaus**: the same for the steady cases at the Figure 3 angle(s) (the plateaus run at
  that angle; their own profiles are not in the tracked tables);
* **start-up (Figure 3)**: from rest, I = 0, up to the plateau's largest I;
* **flat plane (Figures 4-5)**: from the largest I at the slope exit (``I_exit_mean`` of
  ``fig5_paired_tracked.csv``, the theory's exit state of each case) down to I = 0 where the layer stops.

A range starting at I = 0 reaches below the lowest I the plane shear measured: there mu(I) is the
fit's extrapolation, mu -> mu_s (saturating law) or mu0 (linear law).
"""
from __future__ import annotations

import csv
import json
from pathlib import Path


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def flow_ranges(incline_json, fig3_csv=None, fig5_csv=None) -> dict:
    """{label: (I_lo, I_hi)} of the flows of the figures (module docstring); I_lo = 0 means "from rest / to rest"."""
    inc = json.loads(Path(incline_json).read_text())
    cases = [c for c in inc.get("cases", []) if c.get("I_bulk_min") is not None]
    out = {}
    if cases:
        out["steady incline flows (calibration)"] = (min(float(c["I_bulk_min"]) for c in cases),
                                                     max(float(c["I_bulk_max"]) for c in cases))
    if fig3_csv is not None and Path(fig3_csv).is_file():
        angles = {float(r["theta"]) for r in _csv(fig3_csv)}
        at = [c for c in cases if float(c["theta"]) in angles]
        if at:
            lo, hi = min(float(c["I_bulk_min"]) for c in at), max(float(c["I_bulk_max"]) for c in at)
            names = ", ".join(f"{a:g}°" for a in sorted(angles))
            out[f"Figure 3 plateaus ({names}: steady flows at that angle)"] = (lo, hi)
            out["Figure 3 start-up (from rest)"] = (0.0, hi)
    if fig5_csv is not None and Path(fig5_csv).is_file():
        ex = [float(r["I_exit_mean"]) for r in _csv(fig5_csv) if r.get("I_exit_mean") not in (None, "", "nan")]
        if ex:
            out["flat plane, Figures 4-5 (exit I down to rest)"] = (0.0, max(ex))
    return out
