"""One slip law for every figure and claim, chosen by a prediction it was not fitted to (issue 17, point 8).

The calibration fits both slip laws (constant slip length ``slip``: ell = s d; proportional
``slip_proportional``: ell = lambda h_flow) to the steady flows; choosing between them by their
chi^2 on the same flows is circular.  Here each law is judged on flows it has not seen, both ways:

* **forward** (the choice): the laws as calibrated on the steady flows predict the steady v_COM of
  Figure 3's plateaus (the acceleration scene, fitted to nothing): per thickness the seed mean of
  the plateau v_COM (the mean over the last ``PLATEAU_SHARE`` of each run, which the steady stop puts
  inside the steady window) against the law's steady v_COM of Eq. 8 on that h_flow, with
  sigma^2 = sem^2 + sigma_model^2 (sem over seeds; sigma_model: the law's 1 sigma, covariance and
  fit-form spread, ``Model.band``);
* **reverse** (reported): each law's slip parameter fitted to the plateaus (mu0, beta, nu kept)
  predicts the steady calibration flows (their group means and sigma from rheology.json).

The law with the smaller forward chi^2 per tested thickness is chosen (ties and fewer than two
tested thicknesses keep the calibration's own choice, said so); ``figure_rheology`` writes the
theory's rheology.json with ``figure_slip_model`` set to it, the calibration's own choice kept as
``figure_slip_model_calibration`` and the test as ``slip_choice_heldout``.
"""
from __future__ import annotations

import json
import math

import numpy as np
from scipy import optimize

import theory
from analysis.science import ensemble
from analysis.science.models import SLIP, SLIP_PROP, Model, load_models, mass_thickness

PLATEAU_SHARE = 0.25
LAWS = (SLIP, SLIP_PROP)
PARAM = {SLIP: ("slip_length_d", (0.0, 100.0)), SLIP_PROP: ("slip_ratio", (0.0, 2.0))}


def plateaus(cases, share=PLATEAU_SHARE) -> list[dict]:
    """Per thickness of Figure 3 (``cases``: (com, attrs) of the acceleration seeds): theta, d, g, mass_h [m]
    (seed mean), v [m/s] the seed mean of the plateau v_COM, its sem and n."""
    out = []
    for g in ensemble.group(cases):
        vs, mh = [], []
        for com, a in g:
            stage = np.asarray(com.get("stage", np.ones(len(com["time"]))))
            v = np.asarray(com["v_com"], float)[stage == 1]
            vs.append(float(np.mean(v[-max(1, int(share * v.size)):])))
            mh.append(mass_thickness(a))
        a0 = g[0][1]
        s = ensemble.mean_sem(vs)
        out.append({"group": ensemble.group_name(a0.get("case", "")), "h_d": float(a0["h_d"]),
                    "theta": float(a0["theta"]), "d": float(a0["d"]), "g": float(a0.get("g", 9.81)),
                    "mass_h": float(np.mean(mh)), "v": s["mean"], "v_sem": s["sem"], "n": s["n"]})
    return sorted(out, key=lambda r: r["h_d"])


def _v_model(model: Model, r, p=None, band=True) -> tuple[float, float]:
    """(steady v_COM of Eq. 8, its 1 sigma) of ``model`` for a flow r (theta, d, g, mass_h) [m/s]."""
    def fn(rh):
        return float(theory.steady_com_velocity(r["mass_h"] / rh.nu, r["d"], r["theta"], rh, r["g"]))

    q = dict(model.params, **(p or {}))
    central = fn(model.rheology(q, r["mass_h"] / q["nu"], r["d"]))
    if not band:
        return central, 0.0
    b = model.band(fn, mass_h=r["mass_h"], d=r["d"])
    return central, float(np.ravel(b.sd)[0])


def _chi2(model, flows, p=None, band=True) -> dict:
    terms, errs = [], []
    for r in flows:
        vm, sm = _v_model(model, r, p, band)
        s2 = (r["v_sem"] if math.isfinite(r["v_sem"]) else 0.0) ** 2 + sm**2
        errs.append(vm / r["v"] - 1.0)
        if s2 > 0:
            terms.append((vm - r["v"]) ** 2 / s2)
    n = len(terms)
    return {"n": n, "chi2": float(sum(terms)), "chi2_per_flow": float(sum(terms)) / n if n else float("nan"),
            "max_abs_err": float(max(abs(e) for e in errs)) if errs else float("nan")}


def steady_flows(rheology: dict) -> list[dict]:
    """The steady calibration groups of rheology.json (in the fit) as flows: v, v_sem = the group's sigma."""
    d = float(rheology["settings"]["d"])
    return [{"group": r["group"], "h_d": float(r["h_d"]), "theta": float(r["theta"]), "d": d,
             "g": float(rheology.get("settings", {}).get("g", 9.81)), "mass_h": float(r["mass_h_mean"]),
             "v": float(r["v_com_final_mean"]), "v_sem": float(r["v_com_final_sigma"]), "n": int(r["n_seeds"])}
            for r in rheology.get("groups", []) if r.get("in_fit", True)]


def refit(model: Model, flows) -> float:
    """The law's slip parameter fitted to ``flows`` (weighted by their sem, mu0, beta, nu kept)."""
    key, (lo, hi) = PARAM[model.name]
    res = optimize.minimize_scalar(lambda x: _chi2(model, flows, {key: x}, band=False)["chi2"], bounds=(lo, hi),
                                   method="bounded", options={"xatol": 1e-6 * (hi - lo)})
    return float(res.x)


def choose(models: dict, fig3: list[dict], steady: list[dict], calibration_choice: str) -> dict:
    """Both directions for each law (module docstring) and the chosen law."""
    rows = []
    if any(law not in models for law in LAWS):
        return {"chosen": calibration_choice, "tested": False, "calibration_choice": calibration_choice,
                "reason": f"the file lacks a slip law ({', '.join(k for k in LAWS if k not in models)}): not tested, "
                          f"the calibration's choice ({calibration_choice}) kept", "rows": [], "reverse_agrees": None}
    for law in LAWS:
        m = models[law]
        key = PARAM[law][0]
        fwd = _chi2(m, fig3)
        rows.append({"direction": "forward", "law": law, "fitted_on": "steady flows", "tested_on": "Figure 3 plateaus",
                     "parameter": key, "value": m.params[key], **fwd})
        tested = [r for r in fig3 if math.isfinite(r["v_sem"])]
        x = refit(m, tested) if len(tested) >= 2 else float("nan")
        rev = _chi2(m, steady, {key: x}, band=False) if math.isfinite(x) else {"n": 0, "chi2": float("nan"),
                                                                                "chi2_per_flow": float("nan"),
                                                                                "max_abs_err": float("nan")}
        rows.append({"direction": "reverse", "law": law, "fitted_on": "Figure 3 plateaus", "tested_on": "steady flows",
                     "parameter": key, "value": x, **rev})
    fw = {r["law"]: r for r in rows if r["direction"] == "forward"}
    rv = {r["law"]: r for r in rows if r["direction"] == "reverse"}
    ok = all(fw[k]["n"] >= 2 and math.isfinite(fw[k]["chi2_per_flow"]) for k in LAWS)
    chosen = min(LAWS, key=lambda k: (fw[k]["chi2_per_flow"], k != calibration_choice)) if ok else calibration_choice
    rev_best = (min(LAWS, key=lambda k: rv[k]["chi2_per_flow"])
                if all(math.isfinite(rv[k]["chi2_per_flow"]) for k in LAWS) else None)
    if not ok:
        reason = (f"fewer than two Figure 3 thicknesses with a seed sem: not tested, the calibration's choice "
                  f"({calibration_choice}) kept")
    else:
        fwd_text = ", ".join(f"{k} {fw[k]['chi2_per_flow']:.3g}" for k in LAWS)
        rev_text = ", ".join(f"{k} {rv[k]['chi2_per_flow']:.3g}" for k in LAWS)
        verdict = "agrees" if rev_best == chosen else f"prefers {rev_best}"
        reason = (f"forward χ² per plateau {fwd_text}: {chosen}; "
                  + (f"the reverse test (fitted on the plateaus, predicting the steady flows) {verdict} ({rev_text})"
                     if rev_best else "the reverse test not computed"))
    for r in rows:
        r["chosen"] = r["law"] == chosen
    return {"chosen": chosen, "tested": ok, "calibration_choice": calibration_choice, "reason": reason, "rows": rows,
            "reverse_agrees": rev_best == chosen if rev_best else None}


NOTES = [
    "The slip law of every figure and claim, chosen by held-out prediction (analysis.science.slip_choice): "
    "forward = the laws as calibrated on the steady flows predicting Figure 3's plateaus (the choice); reverse = "
    "each law's slip parameter fitted to the plateaus predicting the steady flows (reported).  χ² per flow with "
    "σ² = sem² (seeds) + σ_model² (covariance and fit-form spread; reverse: the steady groups' σ, no model band); "
    f"plateau = mean v_COM over the last {100 * PLATEAU_SHARE:g} % of each run; max |err| = the largest "
    "|v_model/v_DEM − 1|.",
]
MD_KEYS = ("direction", "law", "fitted_on", "tested_on", "parameter", "value", "n", "chi2_per_flow", "max_abs_err",
           "chosen")


def figure_rheology(theory_path, com_paths, out_path, csv_path=None, md_path=None) -> dict:
    """File-level entry point (rule ``slip_choice``): the theory's rheology.json with the held-out choice."""
    from analysis.post.h5io import read
    from analysis.science.models import figure_slip_model
    from analysis.science.tables import write_table

    data = json.loads(open(theory_path).read())
    models = load_models(theory_path)
    ch = choose(models, plateaus([read(p) for p in com_paths]), steady_flows(data), figure_slip_model(theory_path))
    data["figure_slip_model_calibration"] = data.get("figure_slip_model")
    data["figure_slip_model"] = ch["chosen"]
    data["slip_choice_heldout"] = {k: v for k, v in ch.items() if k != "rows"} | {"rows": ch["rows"]}
    tmp = f"{out_path}.tmp"
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=2, default=float)
    import os

    os.replace(tmp, out_path)
    if csv_path is not None or md_path is not None:
        write_table(ch["rows"], csv_path, md_path, notes=NOTES + [f"Chosen: {ch['chosen']} ({ch['reason']})."],
                    md_columns=MD_KEYS)
    return ch
