"""Calibrated models handed to the theory: parameters, their covariance, and the flowing thickness.

A ``Model`` is one rheology of ``rheology.json`` (``"paper"``: mu(I) with the rough, no-slip
base, the default; ``"slip"``: the same mu(I) plus a Navier basal slip length), with the
covariance of its parameters, so that every theory curve can carry a band
(``analysis.science.bands.theory_band``).

Thickness handed to the theory (``flowing_thickness``): the theory's layer has uniform solid
fraction nu, so the thickness that carries the DEM's mass at the calibrated flowing solid
fraction nu_flow is

    h_flow = (mass per unit width) / (rho_p nu_flow) = h_settled nu_settled / nu_flow,

with h_settled and nu_settled the settled thickness and bulk solid fraction of the packing
(``h`` and ``nu_settled`` attributes: h_settled is itself area of the grains / (width
nu_settled)).  Theory is always evaluated with (h_flow, nu_flow) together; when the
parameters are sampled for a band, h_flow follows the sampled nu (the mass is fixed).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

import theory

PAPER, SLIP = "paper", "slip"
PARAMS_PAPER = ("mu0", "beta", "nu")
PARAMS_SLIP = ("mu0", "beta", "nu", "slip_length_d")


def _num(attrs, key):
    v = attrs.get(key)
    if v is None or (isinstance(v, str) and v == "none"):
        return None
    return float(v)


def mass_thickness(attrs) -> float:
    """Mass per unit width over rho_p [m] (= h_settled nu_settled); h alone if nu_settled is missing."""
    h = _num(attrs, "h")
    nu_s = _num(attrs, "nu_settled")
    if h is None:
        raise ValueError(f"case {attrs.get('case', '?')}: no thickness attribute 'h'")
    return h * nu_s if nu_s is not None else h


def flowing_thickness(attrs, nu_flow) -> float:
    """h_flow = h_settled nu_settled / nu_flow [m] (module docstring); h_settled if nu_settled is missing."""
    nu_s = _num(attrs, "nu_settled")
    h = _num(attrs, "h")
    if nu_s is None:
        return h
    return h * nu_s / float(nu_flow)


def rheology_from(p: dict) -> theory.Rheology:
    """theory.Rheology from a parameter dict (mu0, beta, nu[, slip_length_d])."""
    slip = float(p.get("slip_length_d", 0.0))
    if slip != 0.0:
        return theory.Rheology(mu0=float(p["mu0"]), beta=float(p["beta"]), nu=float(p["nu"]), slip_length_d=slip)
    return theory.Rheology(mu0=float(p["mu0"]), beta=float(p["beta"]), nu=float(p["nu"]))


@dataclass
class Model:
    """A calibrated rheology: parameter values, their covariance (same order) and a name."""

    name: str
    params: dict
    cov: np.ndarray = field(repr=False)

    def __post_init__(self):
        self.params = {k: float(v) for k, v in self.params.items()}
        self.cov = np.atleast_2d(np.asarray(self.cov, float))
        if self.cov.shape != (len(self.params),) * 2:
            raise ValueError(f"model {self.name}: cov shape {self.cov.shape} for parameters {list(self.params)}")

    @property
    def names(self) -> list:
        return list(self.params)

    @property
    def errors(self) -> dict:
        return {k: float(math.sqrt(max(self.cov[i, i], 0.0))) for i, k in enumerate(self.params)}

    @property
    def has_slip(self) -> bool:
        return self.params.get("slip_length_d", 0.0) > 0

    def rheology(self, p: dict | None = None) -> theory.Rheology:
        q = dict(self.params)
        if p:
            q.update(p)
        return rheology_from(q)

    def band(self, fn, **kw):
        """theory_band of fn(rheology) over this model's covariance (fn gets a theory.Rheology)."""
        from analysis.science.bands import theory_band

        return theory_band(lambda p: fn(rheology_from(p)), self.params, self.cov, **kw)

    def label(self) -> str:
        e = self.errors
        s = (f"μ0 = {self.params['mu0']:.4g} ± {e['mu0']:.2g}, β = {self.params['beta']:.3g} ± {e['beta']:.2g}, "
             f"ν = {self.params['nu']:.3g} ± {e['nu']:.2g}")
        if "slip_length_d" in self.params:
            s += f", ℓ = {self.params['slip_length_d']:.3g} ± {e['slip_length_d']:.2g} d"
        return s

    def to_json(self) -> dict:
        e = self.errors
        sd = np.sqrt(np.clip(np.diag(self.cov), 0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = self.cov / np.outer(sd, sd)
        corr = np.where(np.outer(sd, sd) > 0, corr, np.nan)
        out = {"parameters": list(self.params), **self.params, **{f"{k}_err": v for k, v in e.items()},
               "cov": self.cov.tolist(), "corr": [[None if not math.isfinite(c) else float(c) for c in row]
                                                  for row in corr]}
        out.setdefault("slip_length_d", 0.0)
        return out

    @classmethod
    def from_json(cls, name, block: dict) -> "Model":
        names = block.get("parameters") or list(PARAMS_PAPER)
        return cls(name=name, params={k: block[k] for k in names}, cov=np.asarray(block["cov"], float))


def as_model(rh, name=PAPER) -> Model:
    """A Model from a Model (returned as is) or a bare theory.Rheology (zero covariance: no band)."""
    if isinstance(rh, Model):
        return rh
    p = {"mu0": rh.mu0, "beta": rh.beta, "nu": rh.nu}
    slip = float(getattr(rh, "slip_length_d", 0.0))
    if slip > 0:
        p["slip_length_d"] = slip
    return Model(name=name if slip == 0 else SLIP, params=p, cov=np.zeros((len(p), len(p))))


def load_models(path) -> dict:
    """{"paper": Model, "slip": Model (if present)} from ``rheology.json``.

    Older files (one law, no ``models`` block) give the paper model with cov of (mu0, beta)
    from ``linear.cov`` and var(nu) = nu_err^2.
    """
    with open(path) as fh:
        r = json.load(fh)
    if "models" in r:
        return {name: Model.from_json(name, block) for name, block in r["models"].items()}
    cov = np.zeros((3, 3))
    lin = r.get("linear", {})
    if "cov" in lin:
        cov[:2, :2] = np.asarray(lin["cov"], float)
    else:
        cov[0, 0], cov[1, 1] = r.get("mu0_err", 0.0) ** 2, r.get("beta_err", 0.0) ** 2
    cov[2, 2] = r.get("nu_err", 0.0) ** 2
    return {PAPER: Model(PAPER, {"mu0": r["mu0"], "beta": r["beta"], "nu": r["nu"]}, cov)}


def load_model(path, name=PAPER) -> Model:
    models = load_models(path)
    if name not in models:
        raise KeyError(f"{path}: no model '{name}' (has {sorted(models)})")
    return models[name]
