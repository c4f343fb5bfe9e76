"""Input validation helpers shared by the theory modules (no I/O, no project imports).

Every helper raises ``ValueError`` naming the parameter and the broken condition,
so that bad input never turns into a silent NaN.
"""
from __future__ import annotations

import math

import numpy as np


def _fmt(x) -> str:
    a = np.asarray(x, dtype=float)
    if a.size == 1:
        return f"{float(a.ravel()[0]):g}"
    return f"{a.ravel()[:5].tolist()}" + (" ..." if a.size > 5 else "")


def as_float(name: str, x) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:  # pragma: no cover - message only
        raise ValueError(f"{name} must be a real number or array, got {x!r}") from exc
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {_fmt(a[~np.isfinite(a)] if a.ndim else a)}")
    return a


def positive(name: str, x) -> np.ndarray:
    a = as_float(name, x)
    bad = a <= 0
    if np.any(bad):
        raise ValueError(f"{name} must be > 0, got {_fmt(a[bad] if a.ndim else a)}")
    return a


def nonnegative(name: str, x) -> np.ndarray:
    a = as_float(name, x)
    bad = a < 0
    if np.any(bad):
        raise ValueError(f"{name} must be >= 0, got {_fmt(a[bad] if a.ndim else a)}")
    return a


def n_modes(name: str, n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        if isinstance(n, float) and n.is_integer():
            n = int(n)
        else:
            raise ValueError(f"{name} must be an integer >= 1, got {n!r}")
    if n < 1:
        raise ValueError(f"{name} must be >= 1, got {n}")
    return int(n)


def angle(name: str, x, lo: float = 0.0, hi: float = 90.0) -> np.ndarray:
    """Angle in degrees strictly inside (lo, hi)."""
    a = as_float(name, x)
    bad = (a <= lo) | (a >= hi)
    if np.any(bad):
        raise ValueError(
            f"{name}={_fmt(a[bad] if a.ndim else a)}°: must satisfy {lo:g}° < {name} < {hi:g}°"
        )
    return a


def slope_angle(theta, mu0: float) -> np.ndarray:
    """Slope angle (degrees) on which the flow accelerates: sin(theta) > mu0 cos(theta)."""
    th = angle("theta", theta)
    r = np.radians(th)
    bad = np.sin(r) <= mu0 * np.cos(r)
    if np.any(bad):
        thr = math.degrees(math.atan(mu0))
        vals = th[bad] if th.ndim else th
        v = f"{float(vals):g}" if np.ndim(vals) == 0 else str(np.ravel(vals)[:5].tolist())
        raise ValueError(
            f"theta={v}°: acceleration needs sin(theta) > mu0*cos(theta) "
            f"(theta > {thr:.2f}° for mu0={mu0:g})"
        )
    return th


def depth(y, h) -> np.ndarray:
    """Depth y below the free surface, 0 <= y <= h (h broadcast)."""
    ya = as_float("y", y)
    ha = np.asarray(h, dtype=float)
    tol = 1e-12 * ha
    bad = (ya < -tol) | (ya > ha + tol)
    if np.any(bad):
        raise ValueError(
            f"y must lie in [0, h] (depth below the free surface), got y={_fmt(np.broadcast_to(ya, bad.shape)[bad])}"
            f" for h={_fmt(np.unique(np.broadcast_to(ha, bad.shape)[bad]))}"
        )
    return np.clip(ya, 0.0, ha)


def out(x):
    """Return a Python float for 0-d results, the array otherwise."""
    a = np.asarray(x)
    return float(a) if a.ndim == 0 else a
