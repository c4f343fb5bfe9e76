"""DEM against theory: COM velocity (Eq. 11 and full series), flat-plane distance (Eqs. 18, 19,
numerical solver) and the maximum COM velocity (Eq. 25).

Every function takes arrays loaded from ``com.h5`` / ``profiles.h5`` (``analysis.post.h5io.read``),
their attributes and a ``theory.Rheology``.  Theory is evaluated with the measured settled
thickness ``attrs["h"]`` [m], grain size ``attrs["d"]`` [m], ``attrs["theta"]`` [deg] and
``attrs["g"]``.  Relative errors are L2 ratios over a time window,
err = ||v_DEM - v_th|| / ||v_th||, so a DEM curve equal to 1.05 x theory gives 0.05; ``bias``
is the signed ratio of the time-means minus 1.
"""
from __future__ import annotations

import math

import numpy as np

import theory
from analysis.post.h5io import STAGE_FLAT, STAGE_SLOPE

FULL_MODES = 50


def _f(attrs, key, default=None):
    v = attrs.get(key, default)
    if v is None or (isinstance(v, str) and v == "none"):
        return None
    return float(v)


def relative_error(v_dem, v_th) -> float:
    """||v_dem - v_th||_2 / ||v_th||_2 (NaN if the theory curve is identically zero)."""
    a = np.asarray(v_dem, float)
    b = np.asarray(v_th, float)
    nb = float(np.sqrt(np.sum(b * b)))
    return float(np.sqrt(np.sum((a - b) ** 2)) / nb) if nb > 0 else float("nan")


def bias(v_dem, v_th) -> float:
    """mean(v_dem) / mean(v_th) - 1 (signed)."""
    mb = float(np.mean(v_th))
    return float(np.mean(v_dem) / mb - 1.0) if mb != 0 else float("nan")


def theory_com_velocity(t, attrs, rh: theory.Rheology, n_modes=1) -> np.ndarray:
    """Eq. 11 (n_modes = 1) or the full series' depth average for the case in ``attrs``."""
    return np.asarray(theory.com_velocity(np.asarray(t, float), _f(attrs, "h"), _f(attrs, "d"),
                                          _f(attrs, "theta"), rh, g=_f(attrs, "g", 9.81), n_modes=n_modes))


def slope_part(com) -> np.ndarray:
    """Boolean mask of the slope stage samples."""
    s = np.asarray(com["stage"])
    return s == STAGE_SLOPE


def com_velocity_errors(com, attrs, rh: theory.Rheology, n_full=FULL_MODES) -> dict:
    """v_COM(t) on the slope against Eq. 11 and against the full series (``n_full`` modes).

    Errors over the whole slope stage and over t >= T_run/2 (second half of the slope stage).
    Returns the curves too (keys ``t``, ``v_dem``, ``v_eq11``, ``v_full``) and T = T_1 [s],
    v_inf [m/s].  If theta <= atan(mu0) the theory predicts no flow: curves are zero and
    errors NaN, with ``note`` saying so.
    """
    m = slope_part(com)
    t = np.asarray(com["time"], float)[m]
    t = t - t[0]
    v = np.asarray(com["v_com"], float)[m]
    out = {"case": str(attrs.get("case", "")), "scene": str(attrs.get("scene", "")),
           "h": _f(attrs, "h"), "h_d": _f(attrs, "h_d"), "theta": _f(attrs, "theta"),
           "t": t, "v_dem": v, "t_end": float(t[-1]), "note": ""}
    try:
        v1 = theory_com_velocity(t, attrs, rh, 1)
        vf = theory_com_velocity(t, attrs, rh, n_full)
        T = float(theory.acceleration_time(out["h"], _f(attrs, "d"), out["theta"], rh, _f(attrs, "g", 9.81)))
        vinf = float(v1[-1] / -math.expm1(-t[-1] / T)) if t[-1] > 0 else float("nan")
    except ValueError as exc:
        z = np.zeros_like(t)
        out.update(v_eq11=z, v_full=z, T=float("nan"), v_inf=0.0, note=f"theory: {exc}")
        for k in ("err_eq11_all", "err_eq11_late", "err_full_all", "err_full_late", "bias_eq11_late", "bias_full_late"):
            out[k] = float("nan")
        out.update(_dem_summary(t, v))
        return out
    late = t >= 0.5 * t[-1]
    out.update(
        v_eq11=v1, v_full=vf, T=T, v_inf=vinf,
        err_eq11_all=relative_error(v, v1), err_eq11_late=relative_error(v[late], v1[late]),
        err_full_all=relative_error(v, vf), err_full_late=relative_error(v[late], vf[late]),
        bias_eq11_late=bias(v[late], v1[late]), bias_full_late=bias(v[late], vf[late]),
    )
    out.update(_dem_summary(t, v))
    if abs(out["v_dem_late_mean"]) < 0.01 * max(vinf, 1e-12):
        out["note"] = "DEM layer does not flow (below its h_stop at this angle); theory does"
    return out


def _dem_summary(t, v) -> dict:
    late = t >= 0.5 * t[-1]
    return {"v_dem_late_mean": float(np.mean(v[late]))}


def error_table(rows: list[dict]) -> list[dict]:
    """The scalar columns of ``com_velocity_errors`` results (for CSV/Markdown)."""
    keys = ("scene", "case", "h_d", "h", "theta", "T", "v_inf", "v_dem_late_mean", "t_end", "err_eq11_all",
            "err_eq11_late", "err_full_all", "err_full_late", "bias_eq11_late", "bias_full_late", "note")
    return [{k: r.get(k) for k in keys} for r in rows]


def write_table(rows: list[dict], csv_path=None, md_path=None, floatfmt="{:.4g}") -> None:
    """Write dict rows as CSV and/or a GitHub Markdown table."""
    import csv

    if not rows:
        rows = [{"note": "no cases"}]
    keys = list(rows[0])

    def fmt(x):
        if isinstance(x, float):
            return "nan" if not math.isfinite(x) else floatfmt.format(x)
        return "" if x is None else str(x)

    if csv_path is not None:
        with open(csv_path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow({k: fmt(r.get(k)) for k in keys})
    if md_path is not None:
        lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        lines += ["| " + " | ".join(fmt(r.get(k)) for k in keys) + " |" for r in rows]
        with open(md_path, "w") as fh:
            fh.write("\n".join(lines) + "\n")


# ----------------------------------------------------------------------------- flat plane
def stage_switch(com) -> int:
    """Index of the last slope sample before the flat stage (ValueError if there is no flat stage)."""
    s = np.asarray(com["stage"])
    flat = np.nonzero(s == STAGE_FLAT)[0]
    if flat.size == 0:
        raise ValueError("no flat stage (stage == 2) in this COM series")
    return max(int(flat[0]) - 1, 0)


def measured_runout(com) -> dict:
    """DEM facts at the foot of the slope and on the flat plane.

    L_flat = x_com(end) - x_com(switch) [m]; eps = ke at the switch [J/kg] (includes velocity
    fluctuations); v_exit = v_COM at the switch; t_switch [s]; v_end = v_COM at the end
    (stopped if << v_exit).
    """
    i = stage_switch(com)
    x = np.asarray(com["x_com"], float)
    v = np.asarray(com["v_com"], float)
    ke = np.asarray(com["ke"], float)
    t = np.asarray(com["time"], float)
    return {"L_flat": float(x[-1] - x[i]), "eps": float(ke[i]), "v_exit": float(v[i]),
            "v_exit_max": float(np.max(v[: i + 1])), "t_switch": float(t[i]), "x_switch": float(x[i]),
            "v_end": float(v[-1]), "t_flat": float(t[-1] - t[i]), "eps_com": float(0.5 * v[i] ** 2)}


def solver_runout(H_com, h, d, theta, rh: theory.Rheology, g=9.81, n_nodes=200, n_t=400) -> dict:
    """Numerical model end to end: solve_slope until the COM has travelled H_com/sin(theta),
    then solve_flat (locking) from that exit profile.  Returns eps, v_exit, t_s, L_flat."""
    L = H_com / math.sin(math.radians(theta))
    # time to cover L is at most t where the steady one-mode velocity would: bracket generously
    ts1 = float(theory.slope_exit_time(H_com, h, d, theta, rh, g))
    tmax = 2.0 * ts1 + 1.0
    t = np.linspace(0.0, tmax, n_t)
    sol = theory.solve_slope(t, h, d, theta, rh, g, n_nodes=n_nodes, rtol=1e-8)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (sol.com[1:] + sol.com[:-1]) * np.diff(sol.t))])
    if x[-1] < L:  # pragma: no cover - tmax is generous
        raise RuntimeError("solver slope stage did not reach the slope end")
    ts = float(np.interp(L, x, sol.t))
    sol2 = theory.solve_slope([0.0, ts], h, d, theta, rh, g, n_nodes=n_nodes, rtol=1e-10)
    vs = sol2.v[:, -1]
    # exit kinetic energy per unit mass = (1/2h) int v^2 dy; nodes are not uniform -> trapezoid
    eps = float(0.5 * np.trapezoid(vs**2, sol2.y) / h)
    flat = theory.solve_flat(vs, h, d, rh, g, n_nodes=n_nodes)
    return {"t_s": ts, "v_exit": float(sol2.com[-1]), "eps": eps, "L_flat": float(flat.L_com),
            "t_stop": float(flat.t_stop), "y": sol2.y, "v_s": vs}


def runout_comparison(com, attrs, rh: theory.Rheology, solver=True) -> dict:
    """L_flat from the DEM against Eq. 19 (measured and predicted eps), Eq. 18 and the solver;
    v_COM at the foot against Eq. 25 and Eq. 11 at t_s (Eq. 12)."""
    meas = measured_runout(com)
    h, d, theta, g = _f(attrs, "h"), _f(attrs, "d"), _f(attrs, "theta"), _f(attrs, "g", 9.81)
    H = _f(attrs, "H_com")
    out = {"scene": str(attrs.get("scene", "")), "case": str(attrs.get("case", "")), "theta": theta,
           "H_com": H, "h": h, "h_d": _f(attrs, "h_d"), **{f"dem_{k}": v for k, v in meas.items()}}
    out["eq19_measured_eps"] = float(theory.braking_distance(meas["eps"], rh.mu0, g))
    out["x_measured"] = meas["eps"] / (rh.mu0 * g)
    keys = ("eps_pred", "eq19_pred_eps", "eq18", "x_pred", "t_s_eq12", "v_exit_eq11", "v_exit_eq25",
            "solver_eps", "solver_L_flat", "solver_v_exit", "solver_t_s")
    out.update({k: float("nan") for k in keys})
    out["note"] = ""
    if H is None:
        out["note"] = "no H_com: slope length unknown"
        return out
    try:
        eps = float(theory.exit_kinetic_energy(H, h, d, theta, rh, g))
        ts = float(theory.slope_exit_time(H, h, d, theta, rh, g))
        out.update(
            eps_pred=eps, x_pred=eps / (rh.mu0 * g),
            eq19_pred_eps=float(theory.braking_distance(eps, rh.mu0, g)),
            eq18=float(theory.flat_distance(H, h, d, theta, rh, g)),
            t_s_eq12=ts, v_exit_eq11=float(theory.com_velocity(ts, h, d, theta, rh, g, n_modes=1)),
            v_exit_eq25=float(theory.max_com_velocity(H, theta, rh.mu0, g)),
        )
        if solver:
            s = solver_runout(H, h, d, theta, rh, g)
            out.update(solver_eps=s["eps"], solver_L_flat=s["L_flat"], solver_v_exit=s["v_exit"],
                       solver_t_s=s["t_s"])
    except ValueError as exc:
        out["note"] = f"theory: {exc}"
    L = meas["L_flat"]
    for k in ("eq19_measured_eps", "eq19_pred_eps", "eq18", "solver_L_flat"):
        out[f"ratio_dem_{k}"] = L / out[k] if out[k] and math.isfinite(out[k]) else float("nan")
    out["ratio_vexit_eq25"] = meas["v_exit"] / out["v_exit_eq25"] if math.isfinite(out["v_exit_eq25"]) else float("nan")
    out["ratio_vexit_eq11"] = meas["v_exit"] / out["v_exit_eq11"] if math.isfinite(out["v_exit_eq11"]) else float("nan")
    return out


# ----------------------------------------------------------------------------- Figure 4
def exit_profile(prof, attrs, t_switch) -> dict:
    """DEM profile at the snapshot nearest the stage switch, mapped on theory depths [0, h].

    The flowing layer dilates: its free surface y_top (half bulk solid fraction) lies above
    the settled one.  Depth is rescaled as y' = h (y - y_top)/(h - y_top).
    """
    from analysis.science.calibration import free_surface

    t = np.asarray(prof["time"], float)
    i = int(np.argmin(np.abs(t - t_switch)))
    y = np.asarray(prof["y"], float)
    nu = np.asarray(prof["solid_fraction"], float)[i]
    v = np.asarray(prof["vx"], float)[i]
    h = _f(attrs, "h")
    ytop = free_surface(y, nu)
    ys = h * (y - ytop) / (h - ytop)
    inside = (ys >= 0) & (ys <= h)
    return {"index": i, "time": float(t[i]), "y_top": ytop, "y": ys[inside], "v": v[inside]}


def eq16_profiles(v_s, y, t_rel, h, d, rh: theory.Rheology, g=9.81) -> np.ndarray:
    """Eq. 16 with locking: v = max(0, v_s(y) exp(-t/Tbar) - mu0 g t), Tbar = C(0) h^1.5/(kappa_1^2 sqrt(g) d).

    (Tbar = T(theta) sqrt(cos theta), written with C(0) so that it does not need theta > theta_r.)
    Returns (len(t_rel), len(y)).
    """
    Tb = float(theory.C_coefficient(0.0, rh)) * h**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(g) * d)
    tt = np.asarray(t_rel, float)[:, None]
    v = np.asarray(v_s, float)[None, :] * np.exp(-tt / Tb) - rh.mu0 * g * tt
    return np.maximum(v, 0.0)


def flat_profiles(com, prof, attrs, rh: theory.Rheology, times_rel, n_nodes=200) -> dict:
    """DEM vx(y) on the flat plane at times t - t_switch, Eq. 16 and solve_flat from the DEM exit profile."""
    meas = measured_runout(com)
    ex = exit_profile(prof, attrs, meas["t_switch"])
    h, d, g = _f(attrs, "h"), _f(attrs, "d"), _f(attrs, "g", 9.81)
    t = np.asarray(prof["time"], float)
    t0 = ex["time"]
    idx = [int(np.argmin(np.abs(t - (t0 + tr)))) for tr in times_rel]
    t_rel = np.array([t[i] - t0 for i in idx])
    y_th = np.linspace(0.0, h, 200)
    # exit profile on the theory grid: v = 0 at the base (theory's no-slip), clipped >= 0
    yy = np.concatenate([ex["y"], [h]])
    vv = np.concatenate([ex["v"], [0.0]])
    order = np.argsort(yy)
    v_s = np.maximum(np.interp(y_th, yy[order], vv[order]), 0.0)
    v16 = eq16_profiles(v_s, y_th, t_rel, h, d, rh, g)
    grid_y = theory.solver.make_grid(h, n_nodes).y
    v0 = np.maximum(np.interp(grid_y, yy[order], vv[order]), 0.0)
    v0[-1] = 0.0
    fs = theory.solve_flat(v0, h, d, rh, g, n_nodes=n_nodes, t_eval=np.maximum(t_rel, 0.0))
    ytop = ex["y_top"]
    y_dem = h * (np.asarray(prof["y"], float) - ytop) / (h - ytop)
    # bins with little material (above the surface, partly filled top bin) are masked (NaN)
    nu = np.asarray(prof["solid_fraction"], float)[idx]
    ref = np.nanmedian(np.asarray(prof["solid_fraction"], float)[ex["index"]][
        np.asarray(prof["solid_fraction"], float)[ex["index"]] > 0])
    v_dem = np.where(nu >= 0.5 * ref, np.asarray(prof["vx"], float)[idx], np.nan)
    return {"t_rel": t_rel, "index": idx, "y_dem": y_dem, "v_dem": v_dem,
            "y_th": y_th, "v_eq16": v16, "y_solver": fs.y, "v_solver": fs.v.T, "exit_time": t0,
            "t_switch": meas["t_switch"], "solver_t_stop": fs.t_stop}
