"""Calibration from measured steady flows: the fits combined into ``Calibration`` (rheology.json)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.science import ensemble
from analysis.science.models import (PAPER, SLIP, SLIP_PROP, Model, flowing_thickness, slip_share)
from analysis.science.calibration.measure import (MIN_SNAPSHOTS, N_BASE_D, N_TOP_D, SLIP_FIRST,
                                                  SLIP_VELOCITY, WINDOW_BINS, WINDOW_START_TOL, SteadyCase,
                                                  measure_files, measure_slip)
from analysis.science.calibration.mu_fit import fit_linear, fit_saturating, linear_range
from analysis.science.calibration.slip_fit import constant_slip_test, fit_slip_length, group_sigma, weighted_slope


def _clean(x):
    """JSON-safe copy: numpy -> Python, NaN/inf -> None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


@dataclass
class Calibration:
    """Result of ``calibrate``: the paper's law (top-level numbers), every model with its covariance,
    the slip diagnostics, per-case and per-group (ensemble) rows."""

    mu0: float
    beta: float
    nu: float
    mu0_err: float
    beta_err: float
    nu_err: float
    linear: dict
    saturating: dict
    linear_range_I: tuple
    cases: list
    settings: dict
    models: dict = field(default_factory=dict)
    slip: dict = field(default_factory=dict)
    groups: list = field(default_factory=list)
    holdout: list = field(default_factory=list)
    slip_model: str = SLIP
    slip_model_choice: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        fit_cases = [c for c in self.cases if c.get("in_fit", True)]
        out = {
            "schema": "longrunout.rheology/2",
            "default_model": PAPER,
            "figure_slip_model": self.slip_model,
            "slip_model_choice": self.slip_model_choice,
            "mu0": self.mu0, "beta": self.beta, "nu": self.nu,
            "mu0_err": self.mu0_err, "beta_err": self.beta_err, "nu_err": self.nu_err,
            "slip_length_d": 0.0,
            "models": {name: m.to_json() for name, m in self.models.items()},
            "flowing_thickness": {"definition": "h_flow = h_settled nu_settled / nu_flow (mass per unit width "
                                                "/ (rho_p nu_flow)); the theory gets (h_flow, nu_flow)",
                                  "nu_flow": self.nu},
            "slip": self.slip,
            "linear": self.linear, "saturating": self.saturating, "linear_range_I": list(self.linear_range_I),
            "angles_deg": sorted({c["theta"] for c in fit_cases}),
            "thicknesses_d": sorted({c["h_d"] for c in fit_cases}),
            "thicknesses_m": sorted({round(c["h"], 6) for c in fit_cases}),
            "n_seeds": sorted({int(g["n_seeds"]) for g in self.groups if g.get("in_fit")}),
            "holdout": list(self.holdout),
            "groups": self.groups, "cases": self.cases, "settings": self.settings,
        }
        return _clean(out)

    def model(self, name=PAPER) -> Model:
        return self.models[name]

    def rheology(self, model=PAPER, h_flow=None):
        """theory.Rheology of a model; a proportional slip model needs the case's h_flow [m]."""
        return self.models[model].rheology_at(h_flow, self.settings.get("d"))


def _cov_finite(C, note_list, what):
    C = np.asarray(C, float)
    if not np.all(np.isfinite(C)):
        note_list.append(f"{what}: no error estimate (too few points for the scatter); covariance set to 0")
        return np.where(np.isfinite(C), C, 0.0)
    return C


def _group_stats(g: list[SteadyCase], key, err_key=None) -> tuple[float, float, float]:
    """(mean over seeds, sem over seeds, sigma for a fit) of attribute/slip key over a group."""
    def val(c, k):
        return getattr(c, k) if hasattr(c, k) else c.slip.get(k, float("nan"))
    s = ensemble.mean_sem([val(c, key) for c in g])
    errs = [val(c, err_key) for c in g] if err_key else []
    sig = group_sigma(s["sem"], errs, s["n"]) if err_key else s["sem"]
    return s["mean"], s["sem"], sig


GROUP_KEYS = (("I_mean", "I_err"), ("nu_mean", "nu_err"), ("v_com_final", "v_com_time_sem"),
              ("u_first", "u_first_err"), ("u_app", "u_app_err"), ("gd_base_local", "gd_base_local_err"),
              ("gd_base_bulk", None), ("ell_local_d", None), ("u_app_over_vcom", None),
              ("u_first_over_vcom", None), ("h_flow_d", None), ("mass_h", None))


def group_rows(cases: list[SteadyCase], in_fit) -> list[dict]:
    """One row per ensemble group (seeds pooled): mean, sem (NaN for one seed), fit sigma, resolved = the 95 %
    Student-t half-width t_{n-1} sem (``ensemble.t_halfwidth``; NaN for one seed)."""
    flag = {id(c): bool(f) for c, f in zip(cases, in_fit)}
    rows = []
    for g in ensemble.group(cases, attrs_of=lambda c: c.attrs):
        c0 = g[0]
        r = {"scene": c0.scene, "group": c0.group, "h_d": c0.h_d, "theta": c0.theta,
             "in_fit": flag[id(c0)], "n_seeds": len(g), "seeds": " ".join(str(c.seed) for c in g)}
        for key, err in GROUP_KEYS:
            m, s, sig = _group_stats(g, key, err)
            r[f"{key}_mean"], r[f"{key}_sem"], r[f"{key}_sigma"] = m, s, sig
            r[f"{key}_resolved"] = ensemble.t_halfwidth(s, len(g))
        rows.append(r)
    return rows


PROP_QUANTITY = "slip ratio λ = ℓ/h_flow (one slip share)"
SLIP_CHOICE_RULE = ("the slip model with the lower χ²/dof of its fit to the measured slip velocity; with one "
                    "thickness in the fit the two laws cannot be told apart and the constant slip length is kept")


def choose_slip_model(fits: dict, h_d) -> dict:
    """Which slip law the figures use: {name: fit} of laws fitted to the same slip velocity -> the lower chi^2/dof.

    The constant slip length (``SLIP``) is kept on ties, when a chi^2/dof is unknown, and when the
    fitted flows have one thickness only (the laws then differ by the 0.2 % seed scatter of h_flow).
    """
    chi = {k: f.get("chi2_dof", float("nan")) for k, f in fits.items()}
    n_h = int(np.unique(np.round(np.asarray(h_d, float), 6)).size)
    best = SLIP
    if n_h >= 2 and all(math.isfinite(v) for v in chi.values()):
        best = min(chi, key=lambda k: (chi[k], k != SLIP))
    reason = (f"lower χ²/dof ({', '.join(f'{k} {v:.3g}' for k, v in chi.items())})" if n_h >= 2
              else "one thickness in the fit: the slip laws are not distinguished, constant ℓ kept")
    return {"chosen": best, "rule": SLIP_CHOICE_RULE, "chi2_dof": chi, "n_thicknesses": n_h, "reason": reason}


def _numerics_of(cases: list[SteadyCase]) -> dict:
    """``fidelity``, ``E`` and ``dt_factor`` of the fitted cases, for ``settings``, and ``fidelities``:
    E, dt_factor and the thicknesses of each fidelity.  A scene may run its thicknesses at different
    fidelities (``scenes.<s>.fidelity_by_h``): ``fidelity`` then joins their names and ``E``,
    ``dt_factor`` are None where the fidelities disagree (``fidelities`` gives each)."""
    by: dict[str, dict] = {}
    for c in cases:
        a = c.attrs
        f = by.setdefault(str(a.get("fidelity", "")), {
            "E": float(a["E"]) if "E" in a else None,
            "dt_factor": float(a["dt_factor"]) if "dt_factor" in a else None, "h_d": []})
        if c.h_d not in f["h_d"]:
            f["h_d"].append(c.h_d)
    for f in by.values():
        f["h_d"].sort()

    def one(key):
        values = {f[key] for f in by.values()}
        return values.pop() if len(values) == 1 else None

    return {"fidelity": ",".join(by), "E": one("E"), "dt_factor": one("dt_factor"), "fidelities": by}


def calibrate(cases: list[SteadyCase], tol_linear=0.01, in_fit=None, slip_velocity=SLIP_VELOCITY) -> Calibration:
    """Fit Eq. 5 (group means over seeds), nu_flow, the slip law and the saturating law.

    ``in_fit``: one flag per case (default all True); cases with False are measured and
    reported (``groups``, the calibration check) but not fitted: the hold-out.
    ``slip_velocity``: "apparent" (default) or "first_layer", which measured slip velocity the
    model ``slip`` is fitted to (module docstring); the other is fitted too, as ``slip_first_layer``
    (or, for "first_layer", as ``slip_apparent``).
    """
    if slip_velocity not in ("apparent", "first_layer"):
        raise ValueError(f"slip_velocity must be 'apparent' or 'first_layer', got {slip_velocity!r}")
    in_fit = [True] * len(cases) if in_fit is None else [bool(f) for f in in_fit]
    if len(in_fit) != len(cases):
        raise ValueError(f"in_fit has {len(in_fit)} flags for {len(cases)} cases")
    fit_cases = [c for c, f in zip(cases, in_fit) if f]
    fit_groups = ensemble.group(fit_cases, attrs_of=lambda c: c.attrs)
    thetas = sorted({g[0].theta for g in fit_groups})
    if len(thetas) < 2:
        raise ValueError(f"need steady cases at >= 2 angles, got {len(fit_cases)} case(s) at {thetas}")
    notes: list[str] = []
    mu = np.array([math.tan(math.radians(g[0].theta)) for g in fit_groups])
    I_pts = [_group_stats(g, "I_mean", "I_err") for g in fit_groups]
    I = np.array([p[0] for p in I_pts])
    sI = np.array([p[2] for p in I_pts])
    if not np.all(np.isfinite(sI) & (sI > 0)):
        sI = None
        notes.append("Eq. 5 fit unweighted: a group has no error estimate (one seed, averaged profile)")
    lin = fit_linear(I, mu, sI)
    nu_pts = [_group_stats(g, "nu_mean", "nu_err") for g in fit_groups]
    nus = np.array([p[0] for p in nu_pts])
    nerr = np.array([p[2] for p in nu_pts])
    nu = float(np.mean(nus))
    nu_err = float(max(np.std(nus, ddof=1) / math.sqrt(nus.size) if nus.size > 1 else 0.0,
                       math.sqrt(np.nansum(nerr**2)) / nus.size))
    # flowing thickness and the slip measurements of every case (fit and hold-out)
    for c in cases:
        c.slip = measure_slip(c, flowing_thickness(c.attrs, nu))
    cov3 = np.zeros((3, 3))
    cov3[:2, :2] = _cov_finite(lin["cov"], notes, "Eq. 5 fit")
    cov3[2, 2] = nu_err**2
    p3 = (lin["mu0"], lin["beta"], nu)
    g_ = float(cases[0].attrs.get("g", 9.81))
    th_g = np.array([g[0].theta for g in fit_groups])
    hd_g = np.array([g[0].h_d for g in fit_groups])
    mh_g = np.array([_group_stats(g, "mass_h")[0] for g in fit_groups])
    fits = {}
    for kind, key, err in (("apparent", "u_app", "u_app_err"), ("first_layer", "u_first", "u_first_err")):
        st = [_group_stats(g, key, err) for g in fit_groups]
        u = np.array([s[0] for s in st])
        su = np.array([s[2] for s in st])
        f = fit_slip_length(u, su, th_g, mh_g, g_, p3, cov3)
        f["constant_test"] = constant_slip_test(f, th_g, hd_g)
        f["u"], f["u_sigma"] = u, su
        fits[kind] = f
    d = float(cases[0].d)
    # the second slip law: slip length proportional to h_flow (one lambda = ell / h_flow, one slip share)
    fk = fits[slip_velocity]
    prop = fit_slip_length(fk["u"], fk["u_sigma"], th_g, mh_g, g_, p3, cov3, d=d)
    prop["constant_test"] = constant_slip_test(prop, th_g, hd_g, quantity=PROP_QUANTITY, unit="")
    prop["u"], prop["u_sigma"] = fk["u"], fk["u_sigma"]
    prop["slip_velocity"] = slip_velocity
    models = {PAPER: Model(PAPER, {"mu0": p3[0], "beta": p3[1], "nu": p3[2]}, cov3)}
    other = "first_layer" if slip_velocity == "apparent" else "apparent"
    other_name = SLIP_FIRST if other == "first_layer" else "slip_apparent"
    for name, kind in ((SLIP, slip_velocity), (other_name, other)):
        f = fits[kind]
        s = f["s"]
        if not s >= 0:
            notes.append(f"{name}: fitted slip length {s:.3g} d < 0 (DEM slower than the no-slip theory); clipped to 0")
            s = 0.0
        C4 = _cov_finite(f["cov4"], notes, f"{name} slip fit")
        models[name] = Model(name, {"mu0": p3[0], "beta": p3[1], "nu": p3[2], "slip_length_d": s}, C4)
    lam = prop["s"]
    if not lam >= 0:
        notes.append(f"{SLIP_PROP}: fitted slip ratio {lam:.3g} < 0 (DEM slower than the no-slip theory); clipped to 0")
        lam = 0.0
    models[SLIP_PROP] = Model(SLIP_PROP, {"mu0": p3[0], "beta": p3[1], "nu": p3[2], "slip_ratio": lam},
                              _cov_finite(prop["cov4"], notes, f"{SLIP_PROP} slip fit"))
    choice = choose_slip_model({SLIP: fits[slip_velocity], SLIP_PROP: prop}, hd_g)
    groups = group_rows(cases, in_fit)
    # slip share per group and its scaling with h and theta
    share = []
    s_app = models[SLIP].params["slip_length_d"]
    share_prop = slip_share(models[SLIP_PROP].params["slip_ratio"])
    for r in groups:
        hf = r["h_flow_d_mean"]
        lam_g = s_app / hf if hf else float("nan")
        share.append({"group": r["group"], "scene": r["scene"], "h_d": r["h_d"], "theta": r["theta"],
                      "in_fit": r["in_fit"], "u_app_over_vcom": r["u_app_over_vcom_mean"],
                      "u_app_over_vcom_sem": r["u_app_over_vcom_sem"],
                      "u_first_over_vcom": r["u_first_over_vcom_mean"],
                      "u_first_over_vcom_sem": r["u_first_over_vcom_sem"],
                      "constant_ell_prediction": 5 * lam_g / (2 + 5 * lam_g),
                      "proportional_prediction": share_prop})
    fit_share = [s for s in share if s["in_fit"]]
    scaling = {"per_group": share}
    hs = np.array([s["h_d"] for s in fit_share])
    for key in ("u_app_over_vcom", "u_first_over_vcom"):
        r_ = np.array([s[key] for s in fit_share])
        slope_t, slope_t_err = weighted_slope([s["theta"] for s in fit_share], r_, np.full(r_.size, np.nan))
        if np.unique(hs).size >= 2 and np.all(r_ > 0):
            a, b = np.polyfit(np.log(hs), np.log(r_), 1)
            expo = float(a)
        else:
            expo = float("nan")
        scaling[key] = {"slope_per_deg": slope_t, "slope_per_deg_err": slope_t_err, "power_of_h": expo,
                        "note": "one thickness: h-scaling not measured" if np.unique(hs).size < 2 else ""}
    slip = {
        "slip_velocity": slip_velocity,
        "definition": "ell = s d; theory u_slip = ell * gamma_th = s B(theta) sqrt(g h_flow); s fitted to the "
                      "measured slip velocity of every steady group (module docstring of calibration.py)",
        "fits": {k: {kk: vv for kk, vv in f.items() if kk not in ("cov4", "x")} for k, f in fits.items()},
        "scaling": scaling,
        "verdict": fits[slip_velocity]["constant_test"]["verdict"],
        "proportional": {
            "definition": "ell = lambda h_flow (slip length proportional to the flowing thickness, one lambda "
                          "for every flow); u_slip = lambda (h_flow/d) B(theta) sqrt(g h_flow); slip share "
                          "u_slip / v_COM = 5 lambda / (2 + 5 lambda), constant; lambda fitted like s (same slip "
                          "velocity, same weights); each case's theory: slip_length_d = lambda h_flow / d",
            "lambda": prop["s"], "lambda_err": prop["s_err"],
            "share": slip_share(models[SLIP_PROP].params["slip_ratio"]),
            "share_err": models[SLIP_PROP].slip_share[1],
            **{kk: vv for kk, vv in prop.items() if kk not in ("cov4", "x")}},
        "verdict_proportional": prop["constant_test"]["verdict"],
        "figure_slip_model": choice["chosen"],
        "choice": choice,
    }
    Ib = np.concatenate([c.I[c.bulk] for c in fit_cases])
    mub = np.concatenate([c.mu[c.bulk] for c in fit_cases])
    sat = fit_saturating(Ib, mub)
    rng = linear_range(lin, sat, tol=tol_linear)
    a = fit_cases[0].attrs
    opts = fit_cases[0].options or {"n_top_d": N_TOP_D, "n_base_d": N_BASE_D, "window_bins": WINDOW_BINS,
                                    "window_start_tol": WINDOW_START_TOL, "min_snapshots": MIN_SNAPSHOTS}
    settings = {**opts, "linear_tol_mu": tol_linear, "slip_velocity": slip_velocity,
                "I_range_data": [float(np.nanmin(Ib)), float(np.nanmax(Ib))],
                "scene": ",".join(dict.fromkeys(c.scene for c in fit_cases)),
                **_numerics_of(fit_cases),
                "d": d, "rho_p": float(a.get("rho_p", float("nan"))),
                "lammps_version": str(a.get("lammps_version", "")),
                "profiles_average": sorted({c.averaging for c in cases}),
                "group_sigma": "max(sem over seeds, sqrt(sum sigma_t^2)/n)", "notes": notes}
    rows = []
    for c, f in zip(cases, in_fit):
        r = c.summary()
        r["in_fit"] = bool(f)
        rows.append(r)
    holdout = [c.case if not c.scene else f"{c.scene}/{c.case}" for c, f in zip(cases, in_fit) if not f]
    return Calibration(mu0=lin["mu0"], beta=lin["beta"], nu=nu, mu0_err=lin["mu0_err"], beta_err=lin["beta_err"],
                       nu_err=nu_err, linear=lin, saturating=sat, linear_range_I=rng, cases=rows, settings=settings,
                       models=models, slip=_clean(slip), groups=groups, holdout=holdout,
                       slip_model=choice["chosen"], slip_model_choice=_clean(choice))


# ----------------------------------------------------------------------------- calibration check


def slip_lines(cal: Calibration) -> list[str]:
    """The slip-law lines of the calibration check's notes: both laws, their constancy tests and the choice."""
    out = []
    sv = cal.slip.get("slip_velocity", SLIP_VELOCITY)
    if SLIP in cal.models:
        m = cal.models[SLIP]
        out.append(f"Slip law 1, constant slip length ({sv} slip velocity): ℓ = {m.params['slip_length_d']:.3g} "
                   f"± {m.errors['slip_length_d']:.2g} d; {cal.slip.get('verdict', '')}.")
    if SLIP_PROP in cal.models:
        m = cal.models[SLIP_PROP]
        sh, she = m.slip_share
        out.append(f"Slip law 2, slip length ∝ flowing thickness ({sv} slip velocity): λ = ℓ/h_flow = "
                   f"{m.params['slip_ratio']:.4g} ± {m.errors['slip_ratio']:.2g} (slip share u_slip/v_COM = "
                   f"{sh:.3g} ± {she:.2g}); {cal.slip.get('verdict_proportional', '')}.")
    ch = cal.slip_model_choice or {}
    if ch:
        out.append(f"Slip model of the figures (Figure 3 'slip' column, the aims above): {cal.slip_model}, "
                   f"{ch.get('reason', '')}.")
    return out


def calibrate_files(pairs, in_fit=None, slip_velocity=SLIP_VELOCITY, **kw) -> tuple[Calibration, list[SteadyCase]]:
    """Calibrate from a list of (com.h5, profiles.h5) paths (``in_fit``: hold-out flags, default all fitted)."""
    cases = measure_files(pairs, **kw)
    return calibrate(cases, in_fit=in_fit, slip_velocity=slip_velocity), cases


def load_rheology(path, model=PAPER, h_flow=None, d=None):
    """theory.Rheology of one model (default: the paper's law, no slip) from a ``rheology.json``.

    ``model="slip_proportional"`` (slip length proportional to the flowing thickness) needs the case's
    flowing thickness ``h_flow`` [m]: slip_length_d = lambda h_flow / d, with ``d`` [m] (default: the
    grain size of the calibration, ``settings.d`` of the file).  The other models ignore h_flow.
    """
    import json

    from analysis.science.models import load_model

    m = load_model(path, model)
    if m.needs_thickness and d is None:
        with open(path) as fh:
            d = json.load(fh).get("settings", {}).get("d")
    return m.rheology_at(h_flow, d)
