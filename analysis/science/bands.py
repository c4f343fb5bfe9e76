"""Confidence bands on theory curves from the covariance of calibrated parameters.

``theory_band(fn, params, cov)`` propagates a Gaussian parameter uncertainty (the fitted
covariance of mu0, beta, nu and, for the slip model, slip_length_d; see
``analysis.science.models.Model``) to any function of those parameters, e.g. a v_COM(t)
curve of the theory.  Every figure draws its theory curves with it.

Two methods:

* ``"linear"`` (default, deterministic, 2 p + 1 evaluations for p parameters): the Jacobian
  J = d fn / d params by central finite differences (step ``rel_step`` x the parameter's
  standard error), var(fn) = diag(J C J^T), band = central +- z sd with z the normal quantile
  of ``level`` (z = 1 for level 0.6827).
* ``"sample"``: ``n_samples`` draws from N(params, C) (seeded, reproducible); draws outside
  the parameters' domain (``bounds``, e.g. mu0 > 0, beta > 0, 0 < nu < 1, slip >= 0) or for
  which ``fn`` raises ValueError (e.g. theta below the sampled angle of repose) are rejected
  and counted; band = the (1 - level)/2 and (1 + level)/2 quantiles of the accepted draws,
  sd = their standard deviation.

In both methods the band is widened, if needed, to contain the central curve fn(params):
lo <= central <= hi everywhere.

``calibration_band`` (with ``models.model_band`` for a calibrated Model: what figures and claims call for a value's total 1σ): the
covariance 1σ above and the fit-form spread (the same fn with the other fitted form of mu(I):
linear against saturating), combined in quadrature (``CalibrationBand``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

# Domain of the calibrated parameters (inclusive lower bound, exclusive upper bound).
BOUNDS = {"mu0": (0.0, math.inf), "beta": (0.0, math.inf), "nu": (0.0, 1.0), "slip_length_d": (0.0, math.inf)}
LEVEL_1SIGMA = 0.682689492


@dataclass
class Band:
    """A theory curve with its confidence band (arrays of the shape fn returns)."""

    central: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    sd: np.ndarray
    level: float
    method: str
    n_ok: int
    n_rejected: int
    # fn(other form of mu(I)) - central, when the band carries the fit-form spread (``with_form_spread``)
    form_delta: np.ndarray | None = None

    def as_dict(self) -> dict:
        return {"central": self.central, "lo": self.lo, "hi": self.hi, "sd": self.sd, "level": self.level,
                "method": self.method, "n_ok": self.n_ok, "n_rejected": self.n_rejected,
                "form_delta": self.form_delta}


def with_form_spread(band: Band, fn, form_params: dict) -> Band:
    """``band`` widened by the fit-form spread delta = fn(form_params) - central, in quadrature:
    sd -> hypot(sd, delta), each half-width h -> hypot(h, z delta) (z of the band's level).
    A form for which fn raises ValueError (no flow at this angle) leaves the band as it is (form_delta NaN)."""
    c = np.asarray(band.central, float)
    try:
        delta = np.asarray(fn(dict(form_params)), float) - c
    except ValueError:
        return Band(band.central, band.lo, band.hi, band.sd, band.level, band.method, band.n_ok, band.n_rejected,
                    np.full_like(c, np.nan))
    z = float(stats.norm.ppf(0.5 + 0.5 * band.level))
    lo = c - np.hypot(c - np.asarray(band.lo, float), z * delta)
    hi = c + np.hypot(np.asarray(band.hi, float) - c, z * delta)
    return Band(central=band.central, lo=lo, hi=hi, sd=np.hypot(np.asarray(band.sd, float), delta), level=band.level,
                method=band.method, n_ok=band.n_ok, n_rejected=band.n_rejected, form_delta=delta)


def _vector(params, names):
    if isinstance(params, dict):
        names = list(params) if names is None else list(names)
        return names, np.array([float(params[n]) for n in names])
    if names is None:
        raise ValueError("params given as a sequence: pass names too")
    return list(names), np.asarray(params, float)


def _inside(names, x, bounds) -> bool:
    for n, v in zip(names, x):
        lo, hi = bounds.get(n, (-math.inf, math.inf))
        if not (lo <= v < hi) or not math.isfinite(v):
            return False
    return True


def theory_band(fn, params, cov, names=None, method="linear", level=LEVEL_1SIGMA, n_samples=200, seed=0,
                rel_step=0.5, bounds=None) -> Band:
    """Band of ``fn(p)`` (p: dict name -> value) for parameters ~ N(params, cov).

    fn : callable(dict) -> array-like (any shape, fixed), the theory evaluated at one parameter set.
    params : dict name -> value (or a sequence with ``names``); cov : (p, p) covariance in that order.
    method : "linear" | "sample" (module docstring); level : two-sided coverage (default 1 sigma).
    Returns a Band (central = fn(params); lo <= central <= hi; sd the propagated standard deviation).
    A zero covariance gives lo = hi = central.
    """
    names, x0 = _vector(params, names)
    C = np.atleast_2d(np.asarray(cov, float))
    if C.shape != (x0.size, x0.size):
        raise ValueError(f"cov has shape {C.shape}, expected {(x0.size, x0.size)} for parameters {names}")
    if not np.all(np.isfinite(C)):
        raise ValueError(f"cov has non-finite entries: {C.tolist()}")
    bounds = dict(BOUNDS, **(bounds or {}))

    def call(x):
        return np.asarray(fn(dict(zip(names, (float(v) for v in x)))), float)

    central = call(x0)
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    if method == "linear":
        sd_p = np.sqrt(np.clip(np.diag(C), 0.0, None))
        J = np.zeros(central.shape + (x0.size,))
        for i in range(x0.size):
            if sd_p[i] == 0:
                continue
            step = rel_step * sd_p[i]
            lo_b = bounds.get(names[i], (-math.inf, math.inf))[0]
            up = x0.copy()
            dn = x0.copy()
            up[i] += step
            dn[i] -= step
            if dn[i] <= lo_b:  # one-sided difference at the edge of the domain
                J[..., i] = (call(up) - central) / step
            else:
                J[..., i] = (call(up) - call(dn)) / (2.0 * step)
        var = np.einsum("...i,ij,...j->...", J, C, J)
        sd = np.sqrt(np.clip(var, 0.0, None))
        z = float(stats.norm.ppf(0.5 + 0.5 * level))
        lo, hi = central - z * sd, central + z * sd
        n_ok, n_rej = 2 * x0.size + 1, 0
    elif method == "sample":
        rng = np.random.default_rng(seed)
        draws = rng.multivariate_normal(x0, C, size=int(n_samples), method="eigh")
        vals, n_rej = [], 0
        for x in draws:
            if not _inside(names, x, bounds):
                n_rej += 1
                continue
            try:
                vals.append(call(x))
            except ValueError:
                n_rej += 1
        if len(vals) < 2:
            raise ValueError(f"theory_band: {n_rej} of {n_samples} parameter draws rejected; no band")
        vals = np.stack(vals)
        lo = np.quantile(vals, 0.5 - 0.5 * level, axis=0)
        hi = np.quantile(vals, 0.5 + 0.5 * level, axis=0)
        sd = np.std(vals, axis=0, ddof=1)
        n_ok = len(vals)
    else:
        raise ValueError(f"method must be 'linear' or 'sample', got {method!r}")
    lo = np.minimum(lo, central)
    hi = np.maximum(hi, central)
    return Band(central=central, lo=lo, hi=hi, sd=sd, level=float(level), method=method, n_ok=int(n_ok),
                n_rejected=int(n_rej))


@dataclass
class CalibrationBand:
    """A theory value with its calibration 1σ (covariance) and its fit-form spread.

    sd_cov: the 1σ propagated from the calibration covariance (``method`` "linear": J C J^T with
    the finite-difference Jacobian of ``theory_band``; "sample": the standard deviation of draws);
    form_delta: fn(other form) - fn(central), signed (NaN without a second form); sd: the two in
    quadrature, the total 1σ every curve, band and claim value carries; lo, hi = central -+ sd.
    """

    central: np.ndarray
    sd_cov: np.ndarray
    form_delta: np.ndarray
    sd: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    method: str

    def as_dict(self) -> dict:
        return {"central": self.central, "sd_cov": self.sd_cov, "form_delta": self.form_delta, "sd": self.sd,
                "lo": self.lo, "hi": self.hi, "method": self.method}


def calibration_band(fn, params, cov, form_params=None, names=None, method="linear", **kw) -> CalibrationBand:
    """Band of ``fn(p)`` (p: dict) with the calibration's 1σ and the fit-form spread (``CalibrationBand``).

    ``form_params``: the parameters of the other fitted form of mu(I) (e.g. ``models.saturating_form``;
    only the names it holds override ``params``); None: no form spread (form_delta NaN, sd = sd_cov).
    Other keywords go to ``theory_band`` (bounds, n_samples, seed, rel_step).
    """
    names, x0 = _vector(params, names)
    p0 = dict(zip(names, (float(v) for v in x0)))
    b = theory_band(fn, p0, cov, names=names, method=method, level=LEVEL_1SIGMA, **kw)
    central = np.asarray(b.central, float)
    if form_params is not None:
        delta = np.asarray(fn({**p0, **{k: float(v) for k, v in form_params.items() if k in p0}}), float) - central
        sd = np.hypot(np.asarray(b.sd, float), delta)
    else:
        delta = np.full_like(central, np.nan)
        sd = np.asarray(b.sd, float)
    return CalibrationBand(central=central, sd_cov=np.asarray(b.sd, float), form_delta=delta, sd=sd,
                           lo=central - sd, hi=central + sd, method=method)
