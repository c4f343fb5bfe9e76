"""DEM against theory on the flat plane, depth by depth (Figure 4): the DEM exit profile mapped on
the theory's depths, Eq. 16 with locking and the numerical solver started from that profile.

Inputs as in :mod:`analysis.science.compare` (``com.h5``, ``profiles.h5`` arrays, their attributes,
a model); theory depths span the model's flowing thickness h_flow.  Depths in m, times in s
(relative to the stage switch), velocities in m/s.
"""
from __future__ import annotations

import math

import numpy as np

import theory
from analysis.science.compare import _f, _rh, theory_thickness
from analysis.science.compare_runout import measured_runout


def exit_profile(prof, attrs, t_switch, h_theory=None) -> dict:
    """DEM profile at the snapshot nearest the stage switch, mapped on theory depths [0, h_theory].

    The flowing layer dilates: its free surface y_top (half bulk solid fraction) lies above
    the settled one; the base stays at y = h (settled).  Depth is mapped linearly from
    [y_top, h] onto [0, h_theory], y' = h_theory (y - y_top)/(h - y_top); h_theory defaults to
    the settled h (pass the model's h_flow).
    """
    from analysis.science.calibration import free_surface

    t = np.asarray(prof["time"], float)
    i = int(np.argmin(np.abs(t - t_switch)))
    y = np.asarray(prof["y"], float)
    nu = np.asarray(prof["solid_fraction"], float)[i]
    v = np.asarray(prof["vx"], float)[i]
    h = _f(attrs, "h")
    ht = h if h_theory is None else float(h_theory)
    ytop = free_surface(y, nu)
    ys = ht * (y - ytop) / (h - ytop)
    inside = (ys >= 0) & (ys <= ht)
    return {"index": i, "time": float(t[i]), "y_top": ytop, "y": ys[inside], "v": v[inside], "h_theory": ht}


def eq16_profiles(v_s, y, t_rel, h, d, rh: theory.Rheology, g=9.81) -> np.ndarray:
    """Eq. 16 with locking: v = max(0, v_s(y) exp(-t/Tbar) - mu0 g t), Tbar = C(0) h^1.5/(kappa_1^2 sqrt(g) d).

    (Tbar = T(theta) sqrt(cos theta), written with C(0) so that it does not need theta > theta_r.)
    Returns (len(t_rel), len(y)).
    """
    Tb = float(theory.C_coefficient(0.0, rh)) * h**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(g) * d)
    tt = np.asarray(t_rel, float)[:, None]
    v = np.asarray(v_s, float)[None, :] * np.exp(-tt / Tb) - rh.mu0 * g * tt
    return np.maximum(v, 0.0)


def flat_profiles(com, prof, attrs, rh, times_rel, n_nodes=200, solver=True) -> dict:
    """DEM vx(y) on the flat plane at times t - t_switch, Eq. 16 and solve_flat from the DEM exit profile.

    Theory depths span the model's h_flow (``exit_profile``).
    """
    rh = _rh(rh)
    meas = measured_runout(com, attrs)
    h, d, g = _f(attrs, "h"), _f(attrs, "d"), _f(attrs, "g", 9.81)
    hf = theory_thickness(attrs, rh)
    ex = exit_profile(prof, attrs, meas["t_switch"], hf)
    t = np.asarray(prof["time"], float)
    t0 = ex["time"]
    idx = [int(np.argmin(np.abs(t - (t0 + tr)))) for tr in times_rel]
    t_rel = np.array([t[i] - t0 for i in idx])
    y_th = np.linspace(0.0, hf, 200)
    # exit profile on the theory grid: v = 0 at the base (theory's no-slip), clipped >= 0
    yy = np.concatenate([ex["y"], [hf]])
    vv = np.concatenate([ex["v"], [0.0]])
    order = np.argsort(yy)
    v_s = np.maximum(np.interp(y_th, yy[order], vv[order]), 0.0)
    v16 = eq16_profiles(v_s, y_th, t_rel, hf, d, rh, g)
    out = {"t_rel": t_rel, "index": idx, "y_th": y_th, "v_s": v_s, "v_eq16": v16, "exit_time": t0,
           "t_switch": meas["t_switch"], "h_flow": hf, "switch_source": meas["switch_source"]}
    if solver:
        grid_y = theory.solver.make_grid(hf, n_nodes).y
        v0 = np.maximum(np.interp(grid_y, yy[order], vv[order]), 0.0)
        v0[-1] = 0.0
        fs = theory.solve_flat(v0, hf, d, rh, g, n_nodes=n_nodes, t_eval=np.maximum(t_rel, 0.0))
        out.update(y_solver=fs.y, v_solver=fs.v.T, solver_t_stop=fs.t_stop)
    ytop = ex["y_top"]
    y_dem = hf * (np.asarray(prof["y"], float) - ytop) / (h - ytop)
    # bins with little material (above the surface, partly filled top bin) are masked (NaN)
    nu_all = np.asarray(prof["solid_fraction"], float)
    nu = nu_all[idx]
    ref = np.nanmedian(nu_all[ex["index"]][nu_all[ex["index"]] > 0])
    v_dem = np.where(nu >= 0.5 * ref, np.asarray(prof["vx"], float)[idx], np.nan)
    out.update(y_dem=y_dem, v_dem=v_dem)
    return out
