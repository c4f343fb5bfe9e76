"""The creeping layer on the flat plane, measured inside the DEM (Fig. 4; Kamrin's non-local creep).

The paper's Figure 4 shows a creeping layer where the flow stops; Eq. 16 (a local law, no slip)
has none, so motion where Eq. 16 has locked mixes the model's error with creep.  Here the layer is
measured from the DEM alone, from the deceleration profiles (snapshots of v_x(y) and the solid
fraction nu(y), y the depth below the settled surface, bins of height dy):

* deceleration at snapshot k: a(y) = (v_{k+1} - v_{k-1}) / (t_{k+1} - t_{k-1}) [m/s^2];
* normal stress N(y) = g m(y), m the mass per area above y (``calibration.overburden``) [Pa]
  (flat plane: cos 0 = 1);
* shear stress from the momentum balance of the material above y, which only the shear stress at
  y decelerates: tau(y) = -int_top^y rho a dy' [Pa], rho = nu rho_p;
* local friction mu_loc = tau / N and shear rate gdot = -dv/dy (``calibration.shear_rate``).

At each time the *flowing part* reaches down to the first bin inside the layer, deeper than
``calibration.N_TOP_D`` grains (near the surface N -> 0 and tau/N is noise), where mu_loc < mu0; below it a local mu(I) law has no flow.  The *creeping zone* is made of the bins
below the flowing part with gdot > 0 and v > ``V_MIN_SHARE`` of the surface velocity; its thickness
(``creep_d``, in grain diameters) and the e-folding length of the velocity there (``xi_d``: least
squares of ln v against y over the zone, NaN with fewer than 3 bins) are the measures, with
``v_creep_share`` = mean v in the zone / surface v.  Every time until the surface stops
(v_surface < ``V_STOP`` of its value at the switch).  Seeds are pooled by time (the snapshots are on
the same grid after the switch), mean ± Student-t half-width.
"""
from __future__ import annotations

import math

import numpy as np

from analysis.science import ensemble
from analysis.science.calibration import N_TOP_D, overburden, shear_rate
from analysis.science.tables import plus_minus

V_MIN_SHARE = 0.01  # a creeping bin moves at more than this share of the surface velocity
V_STOP = 0.02  # the surface has stopped below this share of its velocity at the switch


def creep_profile(y, v_prev, v, v_next, dt2, nu, mu0, rho_p, dy, d, g=9.81) -> dict:
    """The measures of one snapshot (module docstring); ``dt2`` = t_{k+1} - t_{k-1} [s], lengths in m.

    Returns flowing (depth of the flowing part) [m], creep (thickness of the creeping zone) [m], xi [m],
    v_creep_share, v_surface [m/s], mu_loc (array), inside (mask of the bins inside the layer).
    """
    y, v, nu = (np.asarray(q, float) for q in (y, v, nu))
    ref = 0.5 * np.nanmedian(nu[nu > 0.2 * np.nanmax(nu)])
    inside = nu >= ref
    a = (np.asarray(v_next, float) - np.asarray(v_prev, float)) / dt2
    rho = nu * rho_p
    N = g * overburden(y, nu, rho_p, dy)
    tau = -(np.cumsum(rho * a * dy) - 0.5 * rho * a * dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_loc = np.where(N > 0, tau / N, np.nan)
    gd = shear_rate(y, v)
    idx = np.nonzero(inside)[0]
    nan = float("nan")
    out = {"flowing": nan, "creep": 0.0, "xi": nan, "v_creep_share": 0.0, "v_surface": nan, "mu_loc": mu_loc,
           "inside": inside}
    if idx.size == 0:
        return out
    v_surf = float(np.nanmax(v[idx]))
    out["v_surface"] = v_surf
    # the top N_TOP_D grains are left out of the search: there N -> 0 and tau/N is noise
    top = y[idx[0]] + N_TOP_D * d
    below = [i for i in idx if y[i] >= top and math.isfinite(mu_loc[i]) and mu_loc[i] < mu0]
    if not below:
        out["flowing"] = float(y[idx[-1]] - y[idx[0]] + dy)
        return out
    i0 = below[0]
    out["flowing"] = float(y[i0] - y[idx[0]])
    zone = [i for i in idx if i >= i0 and gd[i] > 0 and v[i] > V_MIN_SHARE * v_surf]
    if not zone:
        return out
    out["creep"] = float(len(zone) * dy)
    out["v_creep_share"] = float(np.mean(v[zone]) / v_surf) if v_surf > 0 else nan
    if len(zone) >= 3:
        slope = np.polyfit(y[zone], np.log(v[zone]), 1)[0]
        out["xi"] = float(-1.0 / slope) if slope < 0 else nan
    return out


def creep_series(prof, attrs, t_switch, mu0) -> list[dict]:
    """Per snapshot after the switch (central differences in time): t_rel [s], flowing_d, creep_d, xi_d,
    v_creep_share, v_surface [m/s], until the surface stops (module docstring)."""
    t = np.asarray(prof["time"], float)
    y = np.asarray(prof["y"], float)
    V = np.asarray(prof["vx"], float)
    NU = np.asarray(prof["solid_fraction"], float)
    d, rho_p, g = float(attrs["d"]), float(attrs.get("rho_p", 2500.0)), float(attrs.get("g", 9.81))
    dy = float(attrs.get("bin_height", np.median(np.diff(y))))
    k0 = int(np.argmin(np.abs(t - t_switch)))
    inside0 = NU[k0] >= 0.5 * np.nanmedian(NU[k0][NU[k0] > 0.2 * np.nanmax(NU[k0])])
    v0 = float(np.nanmax(V[k0][inside0]))
    rows = []
    for k in range(k0 + 1, t.size - 1):
        c = creep_profile(y, V[k - 1], V[k], V[k + 1], t[k + 1] - t[k - 1], NU[k], mu0, rho_p, dy, d, g)
        if not (c["v_surface"] > V_STOP * v0):
            break
        rows.append({"t_rel": float(t[k] - t[k0]), "flowing_d": c["flowing"] / d, "creep_d": c["creep"] / d,
                     "xi_d": c["xi"] / d, "v_creep_share": c["v_creep_share"], "v_surface": c["v_surface"]})
    return rows


KEYS = ("flowing_d", "creep_d", "xi_d", "v_creep_share", "v_surface")


def creep_table(cases, mu0) -> list[dict]:
    """Seeds pooled by time (rounded to 1e-6 s): n, and mean / sem / t half-width of every measure.

    ``cases``: (com, profiles, attrs) per seed; t_switch from ``compare_runout.measured_runout``."""
    from analysis.science.compare_runout import measured_runout

    by: dict = {}
    for com, prof, attrs in cases:
        ts = measured_runout(com, attrs)["t_switch"]
        for r in creep_series(prof, attrs, ts, mu0):
            by.setdefault(round(r["t_rel"], 6), []).append(r)
    out = []
    for t_rel in sorted(by):
        rs = by[t_rel]
        row = {"t_rel": t_rel, "n_seeds": len(rs)}
        row.update(ensemble.summarize(rs, KEYS))
        out.append(row)
    return out


def md_rows(table) -> list[dict]:
    """The reader's columns of fig4_creep.md."""
    return [{"t − t_s [s]": f"{r['t_rel']:.3g}", "n": r["n_seeds"],
             "flowing part [d]": plus_minus(r["flowing_d_mean"], r["flowing_d_resolved"]),
             "creeping zone [d]": plus_minus(r["creep_d_mean"], r["creep_d_resolved"]),
             "ξ [d]": plus_minus(r["xi_d_mean"], r["xi_d_resolved"]),
             "v_creep / v_surface": plus_minus(r["v_creep_share_mean"], r["v_creep_share_resolved"]),
             "v_surface [m/s]": plus_minus(r["v_surface_mean"], r["v_surface_resolved"])} for r in table]


NOTES = [
    "Figure 4, the creeping layer measured inside the DEM (analysis.science.creep): μ_loc = τ/N from the momentum "
    "balance of the material above each depth (τ = −∫ρ ∂v/∂t dy, N = g ∫ρ dy, central differences between "
    "snapshots); flowing part: from the surface to the first depth with μ_loc < μ0; creeping zone: the bins below "
    f"it with γ̇ > 0 and v > {V_MIN_SHARE:g} v_surface; ξ: e-folding length of v there; until v_surface < "
    f"{V_STOP:g} of its value at the switch.",
    ensemble.T_INTERVAL_NOTE,
]
