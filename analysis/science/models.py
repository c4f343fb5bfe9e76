"""Calibrated models handed to the theory: parameters, their covariance, and the flowing thickness.

A ``Model`` is one rheology of ``rheology.json`` (``"paper"``: mu(I) with the rough, no-slip
base, the default; ``"slip"``: the same mu(I) plus one constant Navier basal slip length
ell = ``slip_length_d`` d; ``"slip_proportional"``: the same mu(I) plus a slip length proportional
to the flowing thickness, ell = lambda h_flow with lambda = ``slip_ratio`` constant, i.e. a constant
slip share u_slip / v_COM = 5 lambda / (2 + 5 lambda)), with the covariance of its parameters, so
that every theory curve can carry a band (``analysis.science.bands.theory_band``).

Slip laws (``Model.slip_law``): "none", "constant" (parameter ``slip_length_d``) or
"proportional" (parameter ``slip_ratio``).  A proportional model has no single
``theory.Rheology``: its slip length depends on the case, slip_length_d = lambda h_flow / d, so it
is built per case with ``Model.rheology_at(h_flow, d)``, and its bands with
``Model.band(fn, mass_h=..., d=...)`` (h_flow = mass_h / nu follows the sampled nu).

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
from analysis.science.bands import CalibrationBand, calibration_band, theory_band, with_form_spread

PAPER, SLIP, SLIP_PROP = "paper", "slip", "slip_proportional"
PARAMS_PAPER = ("mu0", "beta", "nu")
PARAMS_SLIP = ("mu0", "beta", "nu", "slip_length_d")
PARAMS_SLIP_PROP = ("mu0", "beta", "nu", "slip_ratio")


def slip_share(slip_ratio: float) -> float:
    """u_slip / v_COM,inf = 5 lambda / (2 + 5 lambda) of the theory's steady state (lambda = ell / h)."""
    lam = float(slip_ratio)
    return 5.0 * lam / (2.0 + 5.0 * lam)


def slip_ratio_of_share(share: float) -> float:
    """lambda = 2 s / (5 (1 - s)), the inverse of ``slip_share``."""
    s = float(share)
    return 2.0 * s / (5.0 * (1.0 - s))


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


def rheology_from(p: dict, h_flow=None, d=None) -> theory.Rheology:
    """theory.Rheology from a parameter dict (mu0, beta, nu[, slip_length_d | slip_ratio]).

    With ``slip_ratio`` (slip length proportional to the flowing thickness) the thickness is
    needed: slip_length_d = slip_ratio h_flow / d (``h_flow``, ``d`` in m); ValueError without it.
    """
    if "slip_ratio" in p:
        if h_flow is None or d is None:
            raise ValueError("slip length proportional to the flowing thickness (slip_ratio): the rheology "
                             "depends on the case, give h_flow and d (Model.rheology_at)")
        slip = float(p["slip_ratio"]) * float(h_flow) / float(d)
    else:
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
    # mu0, beta, nu of the other fitted form of mu(I) (``load_models`` sets it from the file): ``band``
    # then carries the fit-form spread with the covariance 1σ (bands.CalibrationBand)
    form: dict | None = field(default=None, repr=False)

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
    def slip_law(self) -> str:
        """"proportional" (ell = slip_ratio h_flow), "constant" (ell = slip_length_d d) or "none"."""
        if "slip_ratio" in self.params:
            return "proportional"
        return "constant" if "slip_length_d" in self.params else "none"

    @property
    def has_slip(self) -> bool:
        return self.params.get("slip_length_d", 0.0) > 0 or self.params.get("slip_ratio", 0.0) > 0

    @property
    def needs_thickness(self) -> bool:
        """True when the rheology depends on the case's flowing thickness (proportional slip law)."""
        return self.slip_law == "proportional"

    @property
    def slip_share(self) -> tuple[float, float]:
        """(u_slip / v_COM, its 1-sigma) of a proportional model: 5 lambda / (2 + 5 lambda); NaN otherwise."""
        if self.slip_law != "proportional":
            return float("nan"), float("nan")
        lam = self.params["slip_ratio"]
        return slip_share(lam), 10.0 / (2.0 + 5.0 * lam) ** 2 * self.errors["slip_ratio"]

    def rheology(self, p: dict | None = None, h_flow=None, d=None) -> theory.Rheology:
        """theory.Rheology of the model (parameters ``p`` override); a proportional model needs h_flow, d [m]."""
        q = dict(self.params)
        if p:
            q.update(p)
        return rheology_from(q, h_flow, d)

    def rheology_at(self, h_flow, d, p: dict | None = None) -> theory.Rheology:
        """theory.Rheology for a case of flowing thickness ``h_flow`` [m] and grain size ``d`` [m].

        Proportional law: slip_length_d = slip_ratio h_flow / d; the other laws ignore h_flow.
        """
        return self.rheology(p, h_flow, d)

    def slip_length_at(self, h_flow, d) -> float:
        """Slip length ell / d of this model for a case of flowing thickness h_flow [m] (0 without slip)."""
        return float(self.rheology_at(h_flow, d).slip_length_d)

    def parameter_function(self, fn, mass_h, d, kw: dict):
        """fn(theory.Rheology) as a function of this model's parameter dict (what the bands sample).

        A proportional model needs ``mass_h`` [m] and ``d`` [m] (each parameter set gets the slip
        length of h_flow = mass_h / nu); sets the bound slip_ratio >= 0 in ``kw``.
        """
        if not self.needs_thickness:
            return lambda p: fn(rheology_from(p))
        if mass_h is None or d is None:
            raise ValueError(f"model {self.name}: slip length proportional to h_flow, band needs mass_h and d")
        kw.setdefault("bounds", {"slip_ratio": (0.0, math.inf)})
        return lambda p: fn(rheology_from(p, float(mass_h) / p["nu"], d))

    def band(self, fn, mass_h=None, d=None, **kw):
        """theory_band of fn(rheology) over this model's covariance (fn gets a theory.Rheology), widened by
        the fit-form spread when the model knows its other form (``form``; ``with_form=False``: not).

        For a proportional model pass ``mass_h`` (= h nu_settled, mass per unit width / rho_p [m]) and
        ``d`` [m]: each parameter set gets the slip length of h_flow = mass_h / nu (the sampled nu),
        as the theory's thickness follows nu (module docstring of the models).  Other models ignore them.
        """
        with_form = kw.pop("with_form", True)
        f = self.parameter_function(fn, mass_h, d, kw)
        b = theory_band(f, self.params, self.cov, **kw)
        if with_form and self.form:
            b = with_form_spread(b, f, {**self.params, **self.form})
        return b

    def label(self) -> str:
        e = self.errors
        s = (f"μ0 = {self.params['mu0']:.4g} ± {e['mu0']:.2g}, β = {self.params['beta']:.3g} ± {e['beta']:.2g}, "
             f"ν = {self.params['nu']:.3g} ± {e['nu']:.2g}")
        if "slip_length_d" in self.params:
            s += f", ℓ = {self.params['slip_length_d']:.3g} ± {e['slip_length_d']:.2g} d"
        if "slip_ratio" in self.params:
            sh, she = self.slip_share
            s += (f", ℓ/h_flow = λ = {self.params['slip_ratio']:.3g} ± {e['slip_ratio']:.2g} "
                  f"(slip share {sh:.3g} ± {she:.2g})")
        return s

    def to_json(self) -> dict:
        e = self.errors
        sd = np.sqrt(np.clip(np.diag(self.cov), 0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = self.cov / np.outer(sd, sd)
        corr = np.where(np.outer(sd, sd) > 0, corr, np.nan)
        out = {"parameters": list(self.params), **self.params, **{f"{k}_err": v for k, v in e.items()},
               "cov": self.cov.tolist(), "corr": [[None if not math.isfinite(c) else float(c) for c in row]
                                                  for row in corr], "slip_law": self.slip_law}
        if self.slip_law == "proportional":
            sh, she = self.slip_share
            out.update(slip_share=sh, slip_share_err=she,
                       slip_length_definition="slip_length_d = slip_ratio h_flow / d per case "
                                              "(Model.rheology_at, load_rheology(path, model, h_flow))")
        else:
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

    Each model gets ``form``: mu0, beta, nu of the other fitted form of mu(I) (``saturating_form``),
    so that its bands carry the fit-form spread; None when the file has no second form.

    Older files (one law, no ``models`` block) give the paper model with cov of (mu0, beta)
    from ``linear.cov`` and var(nu) = nu_err^2.
    """
    with open(path) as fh:
        r = json.load(fh)
    if "models" in r:
        models = {name: Model.from_json(name, block) for name, block in r["models"].items()}
        form = _form_params(r)
        for m in models.values():
            m.form = form
        return models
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


def figure_slip_model(path) -> str:
    """Name of the slip model the figures use (``figure_slip_model`` of rheology.json; "slip" in older files)."""
    with open(path) as fh:
        r = json.load(fh)
    name = r.get("figure_slip_model") or SLIP
    return name if name in r.get("models", {}) else SLIP


FORM = "saturating_form"


def saturating_form(path, name=FORM) -> Model | None:
    """The paper's law with the other fitted form of mu(I): the saturating fit of rheology.json
    (mu = mu_s + (mu_2 - mu_s) I / (I0 + I)) linearised on the calibrated range of I.

    mu0 = mu_s, beta = the least-squares slope of mu_sat(I) - mu_s through the origin over 200 points
    evenly spaced in ``settings.I_range_data`` (else ``linear_range_I``), nu of the paper model; zero
    covariance.  Its theory minus the paper model's is the fit-form spread of a claim (the two forms
    fit the same steady flows).  None when the file has no converged saturating fit.
    A file written by ``calibration.sources`` (the theory's rheology.json) names the other form
    itself (``form_alternative``: with a plane-shear source, the linear fit or the saturating fit's
    tangent): that model is returned.
    """
    with open(path) as fh:
        r = json.load(fh)
    p = _form_params(r)
    return None if p is None else Model(name, p, np.zeros((3, 3)))


def _form_params(r: dict) -> dict | None:
    """mu0, beta, nu of the other form of a loaded rheology.json (``saturating_form``), or None."""
    alt = r.get("form_alternative")  # the theory's rheology.json (calibration.sources): the other form, as it is
    if alt and alt.get("model"):
        return {k: float(alt["model"][k]) for k in ("mu0", "beta", "nu")}
    sat = r.get("saturating") or {}
    if not sat.get("ok"):
        return None
    rng = (r.get("settings") or {}).get("I_range_data") or r.get("linear_range_I")
    if not rng:
        return None
    I = np.linspace(float(rng[0]), float(rng[1]), 200)
    f = (float(sat["mu_2"]) - float(sat["mu_s"])) * I / (float(sat["I0"]) + I)
    beta = float(np.sum(I * f) / np.sum(I * I))
    nu = float((r.get("models") or {}).get(PAPER, {}).get("nu", r.get("nu")))
    return {"mu0": float(sat["mu_s"]), "beta": beta, "nu": nu}


def model_band(fn, model: Model, form: Model | None = None, mass_h=None, d=None, method="linear",
               **kw) -> CalibrationBand:
    """``bands.calibration_band`` of fn(theory.Rheology) for a calibrated Model and its other form.

    ``form``: a Model of the other fitted form of mu(I) (its mu0, beta, nu replace the model's; the
    slip law is kept).  A proportional model needs ``mass_h`` [m] and ``d`` [m] (``Model.band``).
    """
    f = model.parameter_function(fn, mass_h, d, kw)
    fp = None if form is None else {k: form.params[k] for k in ("mu0", "beta", "nu")}
    return calibration_band(f, model.params, model.cov, form_params=fp, method=method, **kw)
