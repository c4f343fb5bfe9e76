#!/usr/bin/env python
"""Fit the constants of analysis/dem/stability.py from the bench results.

    .venv/bin/python bench/fit_stability.py      # prints the constants (bench/results/stability_fit.json)

* time-step boundary: analysis.dem.stability.STABILITY_MAP is the table of
  bench/results/stability_boundary.csv (interpolated log-log in Pi); printed here
  as "points" (Pi, largest stable, smallest unstable), with a power-law summary
  DT_MID_REF (Pi/PI_REF)^DT_MAX_EXPONENT through the bracket mid-points.
* largest overlap: upper envelope OVERLAP_A (Pi/PI_REF)^OVERLAP_EXPONENT of the
  max overlaps of every stable run (stability scan + trade-off runs), exponent
  from a log-log fit, prefactor raised to cover every point.
* CPU: from bench/results/scaling.csv (atoms, cost per atom-step).
"""
from __future__ import annotations

import csv
import json

import numpy as np

import lro_bench as b

PI_REF = 2500.0 * 9.81 * 24 * 0.1 / 1.31e10


def pi_load(E, h_d, d=0.1):
    return 2500.0 * 9.81 * h_d * d / E


def _num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


def boundary_fit():
    rows = list(csv.DictReader(open(b.RESULTS / "stability_boundary.csv")))
    pts = []
    for r in rows:
        lo, hi = _num(r["largest_stable_dt"]), _num(r["smallest_unstable_dt"])
        if lo and hi:
            pts.append((pi_load(float(r["E"]), float(r["h_d"])), lo, hi))
    x = np.log(np.array([p[0] for p in pts]) / PI_REF)
    y = np.log(np.sqrt([p[1] * p[2] for p in pts]))
    slope, icpt = np.polyfit(x, y, 1) if len(pts) > 1 else (-1 / 6, y[0])
    return {"DT_MAX_EXPONENT": float(slope), "DT_MID_REF": float(np.exp(icpt)), "points": pts}


def overlap_fit():
    pts = []
    for p in (b.RESULTS / "stability_runs").glob("*.json"):
        r = json.loads(p.read_text())
        ov = [v for v in (r.get("overlap_settle_d"), r.get("overlap_flow_d")) if v is not None and np.isfinite(v)]
        if r.get("settled") and not r.get("lost_atoms") and ov:
            pts.append((pi_load(r["E"], r["h_d"]), max(ov), r["dt_factor"]))
    for p in b.RUNS.glob("*.json"):
        r = json.loads(p.read_text())
        if r.get("ok"):
            s = r["spec"]
            pts.append((pi_load(s["E"], s["h_d"]), max(r["flow"]["max_overlap_d"], r["settle"]["max_overlap_d"]),
                        s["dt_factor"]))
    x = np.log(np.array([p[0] for p in pts]) / PI_REF)
    y = np.log(np.array([p[1] for p in pts]))
    slope, icpt = np.polyfit(x, y, 1)
    a = float(np.exp(icpt + max(y - (icpt + slope * x))))
    return {"OVERLAP_A": a, "OVERLAP_EXPONENT": float(slope), "OVERLAP_A_median": float(np.exp(icpt)),
            "n_points": len(pts)}


def cpu_fit():
    f = json.loads((b.RESULTS / "scaling_fit.json").read_text())
    return {"ATOMS_PER_D2": f["atoms_per_d2"], "ATOMS_PER_D_WIDTH": f["atoms_per_d_width"],
            "CPU_PER_ATOM_STEP": f["cpu_s_per_atom_step_median"]}


def main():
    out = {**boundary_fit(), **overlap_fit(), **cpu_fit()}
    print(json.dumps(out, indent=1, default=float))
    (b.RESULTS / "stability_fit.json").write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
