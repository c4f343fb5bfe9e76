"""DEM against theory at the foot of the slope and on the flat plane: the measured switch and stop
states (``measured_runout``), L_flat against Eq. 19 (measured and predicted exit energy), Eq. 18
and the numerical solver, and v_COM at the foot against Eq. 25 (both prefactors) and Eq. 11 at t_s.

Inputs as in :mod:`analysis.science.compare`: arrays of ``com.h5`` with their attributes and a model;
theory on the model's flowing thickness h_flow.  Lengths in m, times in s, velocities in m/s,
energies per unit mass in J/kg, angles in degrees.
"""
from __future__ import annotations

import math

import numpy as np

import theory
from analysis.post.h5io import STAGE_FLAT
from analysis.science import ensemble
from analysis.science.compare import _f, _rh, theory_thickness


def stage_switch(com) -> int:
    """Index of the last slope sample before the flat stage (ValueError if there is no flat stage)."""
    s = np.asarray(com["stage"])
    flat = np.nonzero(s == STAGE_FLAT)[0]
    if flat.size == 0:
        raise ValueError("no flat stage (stage == 2) in this COM series")
    return max(int(flat[0]) - 1, 0)


SWITCH_KEYS = ("switch_time", "switch_x_com", "switch_v_com", "switch_ke")
STOP_KEYS = ("stop_time", "stop_x_com", "stop_v_com", "stop_ke")


def measured_runout(com, attrs=None) -> dict:
    """DEM facts at the foot of the slope and on the flat plane.

    With the exact switch/stop states in the file attributes (``switch_time``, ``switch_x_com``,
    ``switch_v_com``, ``switch_ke``; ``stop_*``), those are used (``switch_source`` /
    ``stop_source`` = "attributes"); otherwise the last slope sample of the series is the switch
    and the last sample the stop ("series", the sampled approximation).
    L_flat = x_com(stop) - x_com(switch) [m]; eps = ke at the switch [J/kg] (includes velocity
    fluctuations); v_exit = v_COM at the switch (the foot); v_peak (alias v_exit_max) = peak v_COM
    on the slope;
    t_switch [s]; v_end = v_COM at the stop.
    """
    attrs = attrs or {}
    i = stage_switch(com)
    x = np.asarray(com["x_com"], float)
    v = np.asarray(com["v_com"], float)
    ke = np.asarray(com["ke"], float)
    t = np.asarray(com["time"], float)
    sw = {k: _f(attrs, k) for k in SWITCH_KEYS}
    st = {k: _f(attrs, k) for k in STOP_KEYS}
    if all(val is not None for val in sw.values()):
        ts, xs, vs, es, s_src = sw["switch_time"], sw["switch_x_com"], sw["switch_v_com"], sw["switch_ke"], "attributes"
    else:
        ts, xs, vs, es, s_src = float(t[i]), float(x[i]), float(v[i]), float(ke[i]), "series"
    if st["stop_x_com"] is not None and st["stop_time"] is not None:
        te, xe, ve, e_src = st["stop_time"], st["stop_x_com"], st["stop_v_com"], "attributes"
        ve = float(v[-1]) if ve is None else ve
    else:
        te, xe, ve, e_src = float(t[-1]), float(x[-1]), float(v[-1]), "series"
    slope = t <= ts + 1e-12
    vmax = float(max(np.max(v[slope]) if np.any(slope) else -np.inf, vs))
    return {"L_flat": float(xe - xs), "eps": float(es), "v_exit": float(vs), "v_peak": vmax, "v_exit_max": vmax,
            "t_switch": float(ts), "x_switch": float(xs), "v_end": float(ve), "t_flat": float(te - ts),
            "eps_com": float(0.5 * vs**2), "switch_source": s_src, "stop_source": e_src}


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


def eq25(H_com, theta, mu0, g=9.81, approximation="one_mode") -> float:
    """Eq. 25, v_COM^s = c sqrt((1 - mu0/tan th) g H_com), c = 1.25 (one mode, the paper) or sqrt 2 (plug).

    theory.max_com_velocity(approximation=...) when the installed theory has it; otherwise the
    same formula with c = 3 kappa_1/(2 sqrt 5) (one mode) or sqrt(2) (plug start of the full series).
    """
    try:
        return float(theory.max_com_velocity(H_com, theta, mu0, g, approximation=approximation))
    except TypeError:  # pragma: no cover - older theory without the keyword
        c = 3.0 * float(theory.kappa(1)[0]) / (2.0 * math.sqrt(5.0)) if approximation == "one_mode" else math.sqrt(2.0)
        th = math.radians(theta)
        return c * math.sqrt((1.0 - mu0 / math.tan(th)) * g * H_com)


def runout_comparison(com, attrs, rh, solver=True) -> dict:
    """L_flat from the DEM against Eq. 19 (measured and predicted eps), Eq. 18 and the solver;
    v_COM at the foot (and its peak on the slope) against Eq. 25 with both prefactors (1.25 one
    mode, sqrt 2 plug) and against Eq. 11 at t_s (Eq. 12).  Theory on h_flow of the model."""
    rh = _rh(rh)
    meas = measured_runout(com, attrs)
    h_set, d, theta, g = _f(attrs, "h"), _f(attrs, "d"), _f(attrs, "theta"), _f(attrs, "g", 9.81)
    h = theory_thickness(attrs, rh)
    H = _f(attrs, "H_com")
    out = {"scene": str(attrs.get("scene", "")), "case": str(attrs.get("case", "")),
           "group": ensemble.group_name(attrs.get("case", "")), "seed": attrs.get("seed"), "theta": theta,
           "H_com": H, "h": h_set, "h_flow": h, "h_d": _f(attrs, "h_d"), **{f"dem_{k}": v for k, v in meas.items()}}
    out["eq19_measured_eps"] = float(theory.braking_distance(meas["eps"], rh.mu0, g))
    out["x_measured"] = meas["eps"] / (rh.mu0 * g)
    keys = ("eps_pred", "eq19_pred_eps", "eq18", "x_pred", "t_s_eq12", "v_exit_eq11", "v_exit_eq25_one_mode",
            "v_exit_eq25_plug", "solver_eps", "solver_L_flat", "solver_v_exit", "solver_t_s")
    out.update({k: float("nan") for k in keys})
    out["note"] = ""
    if H is None:
        out["note"] = "no H_com: slope length unknown"
    else:
        try:
            eps = float(theory.exit_kinetic_energy(H, h, d, theta, rh, g))
            ts = float(theory.slope_exit_time(H, h, d, theta, rh, g))
            out.update(
                eps_pred=eps, x_pred=eps / (rh.mu0 * g),
                eq19_pred_eps=float(theory.braking_distance(eps, rh.mu0, g)),
                eq18=float(theory.flat_distance(H, h, d, theta, rh, g)),
                t_s_eq12=ts, v_exit_eq11=float(theory.com_velocity(ts, h, d, theta, rh, g, n_modes=1)),
                v_exit_eq25_one_mode=eq25(H, theta, rh.mu0, g, "one_mode"),
                v_exit_eq25_plug=eq25(H, theta, rh.mu0, g, "plug"),
            )
            if solver:
                s = solver_runout(H, h, d, theta, rh, g)
                out.update(solver_eps=s["eps"], solver_L_flat=s["L_flat"], solver_v_exit=s["v_exit"],
                           solver_t_s=s["t_s"])
        except ValueError as exc:
            out["note"] = f"theory: {exc}"
    L = meas["L_flat"]

    def ratio(a, b):
        return a / b if b and math.isfinite(b) else float("nan")

    for k in ("eq19_measured_eps", "eq19_pred_eps", "eq18", "solver_L_flat"):
        out[f"ratio_dem_{k}"] = ratio(L, out[k])
    for approx in ("one_mode", "plug"):
        out[f"ratio_vexit_eq25_{approx}"] = ratio(meas["v_exit"], out[f"v_exit_eq25_{approx}"])
        out[f"ratio_vpeak_eq25_{approx}"] = ratio(meas["v_peak"], out[f"v_exit_eq25_{approx}"])
    out["ratio_vexit_eq11"] = ratio(meas["v_exit"], out["v_exit_eq11"])
    # older names (one-mode Eq. 25)
    out["v_exit_eq25"] = out["v_exit_eq25_one_mode"]
    out["ratio_vexit_eq25"] = out["ratio_vexit_eq25_one_mode"]
    return out
