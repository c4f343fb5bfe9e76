"""Paired differences between fidelities that flow from one settled packing (common random numbers).

Shared by the ``pareto`` and ``validation`` studies: the COM series of a flow record,
the paired difference of two v_COM curves over their common time span, and the
verdicts on a mean ± standard error over seeds.  A difference is *resolved* when
|mean| > 2 SE, *within tolerance* when |mean| + 2 SE <= tolerance, and the study
*resolves* its aim when SE <= resolution.
"""
from __future__ import annotations

import math

import numpy as np

# Points of the common time grid the two v_COM curves are interpolated on.
GRID_POINTS = 401


def com_series(run: dict) -> tuple[np.ndarray, np.ndarray]:
    """COM time [s] and velocity [m/s] of a flow record, starting from rest at t = 0."""
    t = np.concatenate([[0.0], run["com"]["t"]])
    v = np.concatenate([[0.0], run["com"]["v_com"]])
    return t, v


def common_span(runs) -> float:
    """End [s] of the time span every run of ``runs`` covers (the shortest run)."""
    return min(com_series(r)[0][-1] for r in runs)


def velocity_difference(run: dict, ref: dict, t_end: float) -> dict:
    """v_COM of ``run`` against ``ref`` on [0, t_end]: end and time-mean values [m/s], their
    paired differences, the relative difference of the time means and the relative L2 distance."""
    grid = np.linspace(0.0, t_end, GRID_POINTS)
    v_ref = np.interp(grid, *com_series(ref))
    v = np.interp(grid, *com_series(run))
    return {"v_end": v[-1], "v_mean": v.mean(), "dv_end": v[-1] - v_ref[-1], "dv_mean": (v - v_ref).mean(),
            "rel_dv_mean": (v - v_ref).mean() / v_ref.mean(),
            "rel_l2": float(np.linalg.norm(v - v_ref) / np.linalg.norm(v_ref))}


def verdicts(mean: float, se: float, tolerance: float, resolution: float | None = None) -> dict:
    """``resolved`` (|mean| > 2 SE), ``within_tolerance`` (|mean| + 2 SE <= tolerance) and, with a
    ``resolution``, ``resolution_met`` (SE <= resolution); None where the SE is unknown (one seed)."""
    known = math.isfinite(se) and math.isfinite(mean)
    out = {"resolved": bool(abs(mean) > 2 * se) if known else None,
           "within_tolerance": bool(abs(mean) + 2 * se <= tolerance) if known else None}
    if resolution is not None:
        out["resolution_met"] = bool(se <= resolution) if known else None
    return out


def pct(m: float, se: float) -> str:
    """A relative difference and its SE in percent, e.g. ``+0.13 ± 2.13 %``."""
    return f"{100 * m:+.2f} ± {100 * se:.2f} %" if math.isfinite(se) else f"{100 * m:+.2f} %"
