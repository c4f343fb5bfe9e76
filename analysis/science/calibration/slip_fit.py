"""Fits of the Navier basal slip laws (constant slip length, slip length proportional to h_flow)
and the test of whether one law describes every flow (docs/calibration.md)."""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from analysis.science import ensemble


def group_sigma(sem_seeds, time_errs, n):
    """max(sem over seeds, sqrt(sum time_err^2)/n), ignoring NaNs; NaN if neither is known."""
    te = np.asarray([e for e in time_errs if e is not None and math.isfinite(e)], float)
    prop = float(math.sqrt(np.sum(te**2)) / n) if te.size == n and n > 0 else float("nan")
    cands = [x for x in (sem_seeds, prop) if math.isfinite(x)]
    return max(cands) if cands else float("nan")


def _slip_x(theta, mass_h, g, p, d=None) -> np.ndarray:
    """x = B(theta) sqrt(g h_flow) [m/s] per group, h_flow = mass_h / nu: the theory's u_slip per unit s.

    With ``d`` [m] (slip length proportional to h_flow): x' = x h_flow / d, the u_slip per unit lambda.
    """
    from theory import B_coefficient, Rheology

    rh = Rheology(mu0=p[0], beta=p[1], nu=p[2])
    th = np.asarray(theta, float)
    hf = np.asarray(mass_h, float) / p[2]
    x = np.asarray(B_coefficient(th, rh), float) * np.sqrt(g * hf)
    return x if d is None else x * hf / float(d)


def fit_slip_length(u, sigma_u, theta, mass_h, g, p, cov_p, d=None) -> dict:
    """Weighted least-squares s = ell/d in u = s B(theta) sqrt(g h_flow), with (mu0, beta, nu) propagated.

    u, sigma_u, theta, mass_h (= h_settled nu_settled): one entry per group; p = (mu0, beta, nu)
    and cov_p their 3 x 3 covariance.  Returns s, s_err (all sources), s_err_data (slip data
    only), chi2, dof, cov4 (covariance of mu0, beta, nu, s), and the per-group s_g, s_g_err.
    With ``d`` [m] the law is the proportional one, u = lambda (h_flow / d) B sqrt(g h_flow): the
    same fit gives s = lambda = ell / h_flow (dimensionless; ``law`` says which).
    """
    u = np.asarray(u, float)
    su = np.asarray(sigma_u, float)
    weighted = bool(np.all(np.isfinite(su) & (su > 0)))
    w = 1.0 / su**2 if weighted else np.ones_like(u)
    p = np.asarray(p, float)

    def s_of(q):
        x = _slip_x(theta, mass_h, g, q, d)
        return float(np.sum(w * u * x) / np.sum(w * x * x)), x

    s, x = s_of(p)
    res = u - s * x
    dof = u.size - 1
    chi2 = float(np.sum(w * res * res))
    var = 1.0 / float(np.sum(w * x * x))
    if weighted:
        var *= max(1.0, chi2 / dof) if dof > 0 else 1.0
    else:
        var = var * chi2 / dof if dof > 0 else float("nan")
    J = np.zeros(3)
    C = np.asarray(cov_p, float)
    for i in range(3):
        sd = math.sqrt(C[i, i]) if math.isfinite(C[i, i]) and C[i, i] > 0 else 0.0
        step = max(1e-3 * sd, 1e-7 * abs(p[i]), 1e-12)
        up, dn = p.copy(), p.copy()
        up[i] += step
        dn[i] -= step
        J[i] = (s_of(up)[0] - s_of(dn)[0]) / (2 * step)
    C4 = np.zeros((4, 4))
    C4[:3, :3] = C
    C4[:3, 3] = C4[3, :3] = C @ J
    C4[3, 3] = var + J @ C @ J
    with np.errstate(invalid="ignore", divide="ignore"):
        sg = u / x
        sge = (su if weighted else np.full_like(u, np.nan)) / x
    return {"s": s, "s_err": float(math.sqrt(C4[3, 3])) if math.isfinite(C4[3, 3]) else float("nan"),
            "s_err_data": float(math.sqrt(var)) if math.isfinite(var) else float("nan"),
            "chi2": chi2, "dof": int(dof), "chi2_dof": chi2 / dof if dof > 0 else float("nan"),
            "weighted": weighted, "cov4": C4, "s_g": sg, "s_g_err": sge, "x": x,
            "law": "constant" if d is None else "proportional"}


def weighted_slope(x, y, sy):
    """Weighted least-squares slope of y on x and its standard error (NaN if < 3 points or 1 x value)."""
    x, y, sy = (np.asarray(a, float) for a in (x, y, sy))
    ok = np.isfinite(x) & np.isfinite(y)
    x, y, sy = x[ok], y[ok], sy[ok]
    if x.size < 3 or np.unique(x).size < 2:
        return float("nan"), float("nan")
    w = 1.0 / sy**2 if np.all(np.isfinite(sy) & (sy > 0)) else np.ones_like(y)
    coef, cov, chi2, dof = ensemble.weighted_line(x, y, w)
    cov = cov * (max(1.0, chi2 / dof) if np.all(np.isfinite(sy) & (sy > 0)) else chi2 / dof)
    return float(coef[1]), float(math.sqrt(cov[1, 1]))


def constant_slip_test(fit: dict, theta, h_d, quantity="slip length", unit="d") -> dict:
    """Does one slip length describe every group?  chi^2 about the constant and slopes vs theta, h.

    ``quantity``, ``unit``: what the fitted constant is called in the verdict and its unit ("slip
    length", "d"; for the proportional law "slip ratio λ = ℓ/h_flow (one slip share)", "").
    """
    sg, se = np.asarray(fit["s_g"]), np.asarray(fit["s_g_err"])
    s = fit["s"]
    out = {"n_groups": int(sg.size)}
    if sg.size < 2:
        out.update(verdict=f"one steady flow: a constant {quantity} cannot be tested", constant=None)
        return out
    if np.all(np.isfinite(se) & (se > 0)):
        chi2 = float(np.sum(((sg - s) / se) ** 2))
        dof = sg.size - 1
        p = float(stats.chi2.sf(chi2, dof))
    else:
        chi2, dof, p = float("nan"), sg.size - 1, float("nan")
    st, st_err = weighted_slope(theta, sg, se)
    sh, sh_err = weighted_slope(h_d, sg, se)
    out.update(chi2=chi2, dof=int(dof), p_value=p, slope_per_deg=st, slope_per_deg_err=st_err,
               slope_per_d=sh, slope_per_d_err=sh_err,
               h_resolved=bool(np.unique(np.asarray(h_d, float)).size >= 2),
               theta_resolved=bool(np.unique(np.asarray(theta, float)).size >= 2))
    u_ = f"{unit} " if unit else ""
    trend = [f"{name} {v:+.3g} ± {e:.2g} {u_}per {per}" for name, v, e, per in
             (("vs θ:", st, st_err, "degree"), ("vs h:", sh, sh_err, "d of thickness"))
             if math.isfinite(v) and math.isfinite(e) and abs(v) > ensemble.t_quantile(sg.size - 2) * e]
    if not math.isfinite(p):
        verdict = "per-flow errors unknown (one seed, averaged profiles): constancy not tested"
        constant = None
    elif p >= 0.01 and not trend:
        verdict = (f"a constant {quantity} describes the steady flows (χ²/dof = {chi2 / dof:.2f}, p = {p:.2g})")
        constant = True
    else:
        verdict = (f"a constant {quantity} does NOT describe the steady flows (χ²/dof = {chi2 / dof:.2f}, "
                   f"p = {p:.2g}" + ("; trend " + "; ".join(trend) if trend else "") + ")")
        constant = False
    if not out["h_resolved"]:
        verdict += "; one thickness only: the scaling with h is not tested"
    out.update(verdict=verdict, constant=constant)
    return out


# ----------------------------------------------------------------------------- calibration
