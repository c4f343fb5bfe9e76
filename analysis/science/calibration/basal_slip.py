"""Basal slip from the base's own kinematics (issue 18, item 4): the first grain layer's velocity
against the basal shear stress and the local basal shear rate of every steady incline flow.

Per steady case (rows of rheology.json ``cases``, measured by ``calibration.measure``):

* u_first [m/s]: velocity of the lowest flowing bin (the first grain layer);
* gd_base [1/s]: the local basal shear rate, slope of v over the flowing bins within n_base d of the
  base (not the bulk's: the basal layer shears more);
* N_b = rho_p g cos(theta) m [Pa], tau_b = N_b tan(theta) [Pa]: basal normal and shear stress from the
  weight of the layer (m = h_flow nu_flow, its mass per unit area over rho_p; steady: no inertia);
* ell_local = u_first / gd_base [d]: the Navier slip length the base itself shows;
* S = u_first / sqrt(N_b / rho_p) and I_b = gd_base d / sqrt(N_b / rho_p): the slip velocity and the
  basal shear rate in the inertial scale of the basal pressure (dimensionless).

Two laws are fitted on the steady flows: (1) one Navier slip length, u_first = ell gd_base (weighted
mean of ell_local, its error inflated by chi^2/dof > 1, constancy by chi^2 and slopes against theta
and h); (2) a friction law of the base, tau_b / N_b = mu_w + b_w S (weighted line of S on tan theta).
Each predicts a slip velocity; the tracked Figure 3 tables hold no plateau slip velocity u_b, so the
laws are tested on Figure 3 through v_inf (``compare_sources``): the theory with the plane-shear
mu(I) and the Navier slip length of law (1), not refitted.
The plane-shear cell is Lees-Edwards (no walls): it has no base, so no slip is measured there.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from analysis.science import ensemble
from analysis.science.calibration.slip_fit import weighted_slope


def basal_rows(cases: list[dict], nu_flow: float, rho_p: float, d: float, g: float = 9.81) -> list[dict]:
    """One row per steady case (module docstring); ``nu_flow`` the calibration's flowing solid fraction,
    rho_p [kg/m^3], d [m] the grain size, g [m/s^2]."""
    out = []
    for c in cases:
        th = float(c["theta"])
        m = float(c["h_flow"]) * float(nu_flow)
        N = rho_p * g * math.cos(math.radians(th)) * m
        u, ue = float(c["u_first"]), float(c.get("u_first_err", float("nan")))
        gd, gde = float(c["gd_base_local"]), float(c.get("gd_base_local_err", float("nan")))
        scale = math.sqrt(N / rho_p)
        ell = u / gd / d if gd > 0 else float("nan")
        ell_err = abs(ell) * math.hypot(ue / u, gde / gd) if u > 0 and gd > 0 else float("nan")
        out.append({"scene": c.get("scene", ""), "case": c.get("case", ""), "in_fit": bool(c.get("in_fit", True)),
                    "h_d": float(c["h_d"]), "theta": th, "h_flow_d": float(c["h_flow"]) / d,
                    "u_first": u, "u_first_err": ue, "gd_base": gd, "gd_base_err": gde,
                    "N_b": N, "tau_b": N * math.tan(math.radians(th)), "mu_b": math.tan(math.radians(th)),
                    "ell_local_d": ell, "ell_local_d_err": ell_err, "S": u / scale, "S_err": ue / scale,
                    "I_b": gd * d / scale})
    return out


def fit_slip_length(rows: list[dict]) -> dict:
    """Law 1: one ell = weighted mean of ell_local over the fitted rows, chi^2 test and trends."""
    r = [x for x in rows if x["in_fit"] and math.isfinite(x["ell_local_d"]) and x["ell_local_d_err"] > 0]
    ell = np.array([x["ell_local_d"] for x in r])
    se = np.array([x["ell_local_d_err"] for x in r])
    w = 1.0 / se**2
    mean = float(np.sum(w * ell) / np.sum(w))
    chi2 = float(np.sum(((ell - mean) / se) ** 2))
    dof = len(r) - 1
    err = float(math.sqrt(1.0 / np.sum(w)) * math.sqrt(max(1.0, chi2 / dof))) if dof > 0 else float("nan")
    p = float(stats.chi2.sf(chi2, dof)) if dof > 0 else float("nan")
    st, st_e = weighted_slope([x["theta"] for x in r], ell, se)
    sh, sh_e = weighted_slope([x["h_d"] for x in r], ell, se)
    tq = ensemble.t_quantile(len(r) - 2)
    trends = [f"{name} {v:+.3g} ± {e:.2g} d per {unit}" for name, v, e, unit in
              (("vs θ:", st, st_e, "degree"), ("vs h:", sh, sh_e, "d of thickness"))
              if math.isfinite(v) and math.isfinite(e) and abs(v) > tq * e]
    constant = bool(p >= 0.01 and not trends) if math.isfinite(p) else None
    verdict = (f"one slip length ℓ = {mean:.3g} ± {err:.2g} d " + ("describes" if constant else "does NOT describe")
               + f" the first layer of the steady flows (χ²/dof = {chi2 / max(dof, 1):.3g}, p = {p:.2g}"
               + ("; trend " + "; ".join(trends) if trends else "") + ")")
    return {"law": "u_first = ell gd_base", "ell_d": mean, "ell_d_err": err, "chi2": chi2, "dof": dof,
            "chi2_dof": chi2 / dof if dof > 0 else float("nan"), "p_value": p,
            "slope_per_deg": st, "slope_per_deg_err": st_e, "slope_per_d": sh, "slope_per_d_err": sh_e,
            "n_flows": len(r), "constant": constant, "verdict": verdict,
            "error_inflation": "error × sqrt(χ²/dof) when χ²/dof > 1"}


def fit_wall_friction(rows: list[dict]) -> dict:
    """Law 2: tau_b/N_b = mu_w + b_w S, fitted as S = (mu - mu_w)/b_w (noise in S; mu set by the angle)."""
    r = [x for x in rows if x["in_fit"] and x["S_err"] > 0]
    mu = np.array([x["mu_b"] for x in r])
    S = np.array([x["S"] for x in r])
    w = 1.0 / np.array([x["S_err"] for x in r]) ** 2
    coef, cov, chi2, dof = ensemble.weighted_line(mu, S, w)
    cov = cov * max(1.0, chi2 / dof) if dof > 0 else cov
    a, b = float(coef[0]), float(coef[1])
    return {"law": "tau_b/N_b = mu_w + b_w S", "mu_w": -a / b, "b_w": 1.0 / b, "S_intercept": a, "S_slope": b,
            "cov_intercept_slope": np.asarray(cov).tolist(), "chi2": float(chi2), "dof": int(dof),
            "chi2_dof": float(chi2 / dof) if dof > 0 else float("nan"), "n_flows": len(r)}


def predicted_slip(law2: dict, theta, N_b, rho_p) -> float:
    """u_first [m/s] of the friction law of the base at slope theta [deg] and basal pressure N_b [Pa]."""
    S = law2["S_intercept"] + law2["S_slope"] * math.tan(math.radians(float(theta)))
    return float(S * math.sqrt(float(N_b) / float(rho_p)))
