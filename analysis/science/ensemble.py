"""Ensembles over seeds: grouping, mean +- standard error, curve bands, ensemble tables.

Seeds are a sweep like any other parameter: a scene with ``seed: [1, 2, 3]`` gives cases
``..._s1``, ``..._s2``, ...  Cases are grouped by every configured parameter except the seed:
the scene and the swept parameters ``analysis.scenes.SWEPT`` other than ``seed`` (h_d, theta,
H_com, width_d); within a scene every other setting is common to all its cases.  Measured
facts that differ between seeds (settled h, n_grains, switch state, ...) never split a group.

Statistics over the n seeds of a group (``mean_sem``):
    mean = (1/n) sum x_i,   sem = std(x, ddof=1) / sqrt(n),   range = [min x, max x].
One seed gives sem = NaN ("not resolved"), never 0.  The difference an ensemble can resolve is
reported as 2 sem (``resolved`` columns): two ensemble means closer than that are not
distinguishable at ~95 % (for n large; with few seeds the t-quantile is larger).
"""
from __future__ import annotations

import math
import re

import numpy as np

from analysis.scenes import SWEPT

GROUP_KEYS = ("scene",) + tuple(k for k in SWEPT if k != "seed")


def _norm(v):
    if v is None or (isinstance(v, str) and v == "none"):
        return None
    if isinstance(v, (int, float, np.integer, np.floating)):
        return round(float(v), 9)
    return str(v)


def group_key(attrs) -> tuple:
    """The ensemble key of a case: (scene, h_d, theta, H_com, width_d) from its attributes."""
    return tuple(_norm(attrs.get(k)) for k in GROUP_KEYS)


def group_name(case_name: str) -> str:
    """Case name without its seed part: 'h24_theta17_s2' -> 'h24_theta17', 'h24_s1' -> 'h24'."""
    return re.sub(r"_s[0-9]+(?=_|$)", "", str(case_name))


def seed_of(attrs):
    s = attrs.get("seed")
    return None if s is None else int(s)


def group(items, attrs_of=lambda it: it[1]) -> list[list]:
    """Items grouped by ``group_key(attrs_of(item))``, groups in first-seen order, seeds sorted."""
    out: dict[tuple, list] = {}
    for it in items:
        out.setdefault(group_key(attrs_of(it)), []).append(it)
    return [sorted(g, key=lambda it: (seed_of(attrs_of(it)) is None, seed_of(attrs_of(it)) or 0))
            for g in out.values()]


def mean_sem(values) -> dict:
    """mean, sem (NaN for one value), n, min, max of the finite values (module docstring)."""
    x = np.asarray([v for v in np.ravel(np.asarray(values, float)) if math.isfinite(v)], float)
    n = int(x.size)
    if n == 0:
        nan = float("nan")
        return {"mean": nan, "sem": nan, "n": 0, "min": nan, "max": nan}
    sem = float(np.std(x, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return {"mean": float(np.mean(x)), "sem": sem, "n": n, "min": float(np.min(x)), "max": float(np.max(x))}


def summarize(rows: list[dict], keys, ranges=()) -> dict:
    """For each key: ``<key>_mean``, ``<key>_sem``, ``<key>_resolved`` (= 2 sem) over ``rows`` (one
    row per seed), and ``<key>_min``, ``<key>_max`` for the keys in ``ranges``; ``n_seeds`` = len(rows)."""
    out = {}
    for k in keys:
        s = mean_sem([r.get(k) if r.get(k) is not None else float("nan") for r in rows])
        out[f"{k}_mean"], out[f"{k}_sem"] = s["mean"], s["sem"]
        out[f"{k}_resolved"] = 2.0 * s["sem"] if math.isfinite(s["sem"]) else float("nan")
        if k in ranges:
            out[f"{k}_min"], out[f"{k}_max"] = s["min"], s["max"]
    out["n_seeds"] = len(rows)
    return out


def curve_ensemble(ts, vs, t_grid=None) -> dict:
    """Mean, sem, min and max over seeds of curves v_i(t_i), on a common time grid.

    The grid is ``t_grid`` or that of the first curve, cut to the time span all curves cover
    (each curve is linearly interpolated onto it).  Returns t, mean, sem (NaN with one seed),
    lo/hi = mean -+ sem, min, max and n.
    """
    ts = [np.asarray(t, float) for t in ts]
    vs = [np.asarray(v, float) for v in vs]
    if not ts:
        raise ValueError("no curves")
    t_end = min(t[-1] for t in ts)
    t_start = max(t[0] for t in ts)
    grid = np.asarray(ts[0] if t_grid is None else t_grid, float)
    grid = grid[(grid >= t_start - 1e-12) & (grid <= t_end + 1e-12)]
    V = np.stack([np.interp(grid, t, v) for t, v in zip(ts, vs)])
    n = V.shape[0]
    mean = V.mean(axis=0)
    sem = V.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.full(grid.shape, np.nan)
    return {"t": grid, "mean": mean, "sem": sem, "lo": mean - np.nan_to_num(sem), "hi": mean + np.nan_to_num(sem),
            "min": V.min(axis=0), "max": V.max(axis=0), "n": n, "curves": V}


def block_sem(x, n_blocks=5) -> float:
    """Standard error of the mean of a correlated series from ``n_blocks`` block means (NaN if too short)."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size < 2 * n_blocks:
        return float("nan")
    blocks = np.array_split(x, n_blocks)
    m = np.array([b.mean() for b in blocks])
    return float(np.std(m, ddof=1) / math.sqrt(n_blocks))


def weighted_line(x, y, w) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Weighted least-squares line y = a + b x with weights ``w`` (1/sigma^2, or ones).

    Returns (coef = [a, b], cov = inverse normal matrix, chi2 = sum w r^2, dof = n - 2); callers
    decide how to scale ``cov`` by chi2/dof and what too few points means.
    """
    x, y, w = (np.asarray(a, float) for a in (x, y, w))
    X = np.column_stack([np.ones_like(x), x])
    A = X.T @ (w[:, None] * X)
    coef = np.linalg.solve(A, X.T @ (w * y))
    r = y - X @ coef
    return coef, np.linalg.inv(A), float(np.sum(w * r * r)), int(x.size - 2)
