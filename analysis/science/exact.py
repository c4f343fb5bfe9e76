"""The exact theory of one case, with its band: what a claim's DEM value is compared with.

A case is described by ``CaseSpec`` (theta [deg], H_com [m], mass thickness mass_h = h nu_settled
[m], d [m], g [m/s^2]); the theory's thickness is h_flow = mass_h / nu of the parameters used, so
that the band follows the sampled nu (``models.flowing_thickness``).

* Slope phase (``series_exit``): the full series of Eq. 8 (``N_MODES`` modes, basal slip honoured)
  from rest, its COM displacement integrated until it reaches H_com / sin(theta): exit time t_s,
  exit v_COM, exit kinetic energy per unit mass eps = (1/2h) int v^2 dy, and the peak v_COM on the
  slope (= the exit v_COM: the layer accelerates all the way).
* Flat plane: ``compare_runout.solver_runout`` / ``theory.solve_flat`` (no basal slip: the flat-plane
  solver has none).

``value_with_band(fn, spec, model, form)`` evaluates fn(rheology, h_flow) for the model's central
parameters, its 1-sigma from the calibration covariance (linearised, ``Model.band``) and the
fit-form spread |fn(form) - fn(model)| (``models.saturating_form``: the other fitted mu(I)); the
total 1 sigma is the two in quadrature.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

import theory
from analysis.science.models import Model, as_model

N_MODES = 50
N_T = 1500  # time samples of the slope integration (trapezoid on [0, t_max])


@dataclass(frozen=True)
class CaseSpec:
    """One case for the theory: angle [deg], COM drop [m], mass thickness h nu_settled [m], d [m], g [m/s^2]."""

    theta: float
    H_com: float
    mass_h: float
    d: float
    g: float = 9.81

    def h_flow(self, nu) -> float:
        return self.mass_h / float(nu)


def series_exit(H_com, h, d, theta, rh: theory.Rheology, g=9.81, n_modes=N_MODES) -> dict:
    """Exit state of the full series from rest (module docstring): t_s [s], v_exit [m/s], eps [J/kg].

    t_s solves x(t_s) = H_com / sin(theta) with x(t) the trapezoid integral of the series' v_COM on
    N_T samples of [0, t_max], refined by brentq on the interpolated x; eps from the series' velocity
    profile at t_s on 400 Gauss-like nodes (trapezoid on a sqrt-spaced grid).
    """
    L = H_com / math.sin(math.radians(theta))
    s = theory.mode_series(h, d, theta, rh, g, None, n_modes)
    a = g * (math.sin(math.radians(theta)) - rh.mu0 * math.cos(math.radians(theta)))
    if a <= 0:
        raise ValueError(f"theta = {theta} deg at or below the angle of repose of mu0 = {rh.mu0}")
    t_max = math.sqrt(2.0 * L / a)  # a plug at the free acceleration is the fastest possible
    vinf = float(theory.steady_com_velocity(h, d, theta, rh, g))
    t_max = max(t_max, float(s.T[0]) + L / vinf) * 1.5 + 1.0
    t = np.linspace(0.0, t_max, N_T)
    v = np.asarray(s.com(t), float)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    if x[-1] < L:  # pragma: no cover - t_max is generous
        raise RuntimeError("series slope stage did not reach the slope end")
    i = int(np.searchsorted(x, L))

    def xs(tt):  # x(t) between samples i-1 and i, integrated exactly in the trapezoid of the COM curve
        t0 = t[i - 1]
        vv = np.asarray(s.com(np.array([t0, tt])), float)
        return x[i - 1] + 0.5 * (vv[0] + vv[1]) * (tt - t0) - L

    ts = float(optimize.brentq(xs, t[i - 1], t[i], xtol=1e-10)) if i > 0 else 0.0
    w = np.linspace(0.0, 1.0, 401)
    y = h * w * w
    vy = np.asarray(s.velocity(y, ts), float)
    eps = float(0.5 * np.trapezoid(vy * vy, y) / h)
    v_exit = float(np.asarray(s.com(np.array([ts])), float)[0])
    return {"t_s": ts, "v_exit": v_exit, "eps": eps, "T": float(s.T[0]), "y": y, "v_s": vy}


def model_rheology(model, spec: CaseSpec, p=None) -> tuple[theory.Rheology, float]:
    """(theory.Rheology, h_flow [m]) of ``model`` (a Model or a theory.Rheology) for the case, parameters ``p``."""
    m = as_model(model)
    params = dict(m.params, **(p or {}))
    hf = spec.h_flow(params["nu"])
    return m.rheology(params, hf, spec.d), hf


def value_with_band(fn, specs, model, form: Model | None = None) -> dict:
    """fn(*[(rheology, h_flow) per spec]) -> float: central, sd_cov, form_delta, sd (module docstring).

    ``specs``: one CaseSpec or a sequence of them (a ratio of two cases gets both, evaluated with the
    same parameters: the correlated part of their uncertainty cancels).  The covariance band is
    linearised over the model's parameters (``bands.theory_band``), each case getting the
    rheology of its own h_flow = mass_h / nu (a proportional slip law: its own slip length).
    A failing fn (ValueError: no flow at this angle) gives NaN parts, never 0.
    """
    from analysis.science.bands import theory_band

    m = as_model(model)
    specs = (specs,) if isinstance(specs, CaseSpec) else tuple(specs)
    nan = float("nan")

    def at(p):
        return float(fn(*[model_rheology(m, sp, p) for sp in specs]))

    try:
        central = at(None)
    except ValueError:
        return {"central": nan, "sd_cov": nan, "form_delta": nan, "sd": nan}
    try:
        bounds = {"slip_ratio": (0.0, math.inf)} if m.needs_thickness else None
        sd_cov = float(np.ravel(theory_band(at, m.params, m.cov, bounds=bounds).sd)[0])
    except ValueError:
        sd_cov = nan
    form_delta = nan
    if form is not None:
        try:
            form_delta = at({k: form.params[k] for k in ("mu0", "beta", "nu")}) - central
        except ValueError:
            form_delta = nan
    sd = math.hypot(0.0 if not math.isfinite(sd_cov) else sd_cov, 0.0 if not math.isfinite(form_delta) else form_delta)
    return {"central": central, "sd_cov": sd_cov, "form_delta": form_delta, "sd": sd}


def acceleration_time(spec: CaseSpec, rh, h_flow) -> float:
    """T_1 [s] of the case's law (Eq. 8, slip-aware)."""
    return float(theory.acceleration_time(h_flow, spec.d, spec.theta, rh, spec.g))


def threshold_ratio(spec: CaseSpec, rh, h_flow) -> float:
    """h_flow / h_thr (Eq. 15 of the paper's law: mu0, beta, nu of ``rh`` without slip)."""
    r0 = theory.Rheology(mu0=rh.mu0, beta=rh.beta, nu=rh.nu)
    return float(h_flow / theory.threshold_thickness(spec.H_com, spec.d, spec.theta, r0))
