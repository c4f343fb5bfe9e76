"""The cost model's speed and thickness terms refitted on the paper set's own runs.

The timing study (``timing.py``) measures the mechanism on 1 s windows: how many extra
neighbour-list builds a surface speed brings (``builds_per_surface_step``, a count, independent of
the machine) and what one build costs.  The runs of ``make paper`` (``paper_cost_check.csv``: the
LAMMPS loop time of every flow run of the set, on the machine the scaling fit was measured on) are
minutes of developed flow at up to 96 d, and cost more at speed than the windows say.  Here, for
each of them, ratio = loop_s / the slow model's prediction (the scaling fit, no speed factor) and

    ratio = (1 + thickness_cost max(h_d - h_ref, 0)) (1 + build_cost k u_s dt / (skin_d d))

with k = builds_per_surface_step from the timing study, u_s the case's expected surface speed
over the run (:func:`analysis.dem.cost.expected_surface_speed` on the slope up to the theory's
exit time, half the exit's surface speed on a flat plane after it:
:func:`analysis.dem.cost.slope_flat_split`), h_ref = the thickest layer of the scaling fit (the
base model holds up to there).  build_cost and thickness_cost are fitted by least squares on
log(ratio), then refined to minimise the largest |log(ratio / model)| (the aim is every run within
a band, not the mean); leaving each scene out in turn and predicting it from the others gives the
out-of-sample range.
"""
from __future__ import annotations

import numpy as np

from lrobench.tables import num


def _x_and_h(rows: list[dict], cases: dict, kappa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ratio, kappa u dt / (skin d), h_d) of every row whose case is known; u is the time mean of
    the surface speed over the run, slope and flat parts (:func:`analysis.dem.cost.slope_flat_split`)."""
    from analysis.dem.contact import time_step
    from analysis.dem.cost import (CPU_OVERHEAD_S, expected_surface_speed, predict_cpu_seconds, slope_flat_split,
                                   thickness_factor)

    ratio, x, h = [], [], []
    for r in rows:
        case = cases[(r["scene"], r["case"])]
        num_, mat = case.numerics, case.material
        seconds = num(r["simulated_s"])
        dt = time_step(num_["dt_factor"], num_["E"], mat["d"], mat["rho_p"])
        skin = 0.3 if "skin_d" not in r else num(r["skin_d"])  # the set ran with the schema default
        slow = predict_cpu_seconds(case.h_d, case.width_d, seconds, num_["E"], num_["dt_factor"], d=mat["d"],
                                   rho_p=mat["rho_p"], pair_style=num_["pair_style"], skin_d=skin)
        # the scaling fit alone: without the thickness term the tracked model already holds
        slow = (slow - CPU_OVERHEAD_S) / thickness_factor(case.h_d) + CPU_OVERHEAD_S
        ratio.append(num(r["loop_s"]) / slow)
        t_slope, t_flat, u_flat = slope_flat_split(case, seconds)
        u_mean = (t_slope * expected_surface_speed(case, t_slope) + t_flat * u_flat) / seconds
        x.append(kappa * u_mean * dt / (skin * mat["d"]))
        h.append(case.h_d)
    return np.array(ratio), np.array(x), np.array(h)


def _model(p, x_, h_, h_ref):
    return (1 + p[1] * np.maximum(h_ - h_ref, 0.0)) * (1 + p[0] * x_)


def _fit(ratio, x, h, h_ref):
    """build_cost, thickness_cost: least squares on log(ratio), then refined to the smallest
    largest |log(measured / predicted)| (minimax: every run as close as the model allows), solved
    as min t subject to -t <= log(ratio / model) <= t (SLSQP: converges to its tolerance, so the
    result does not hang on round-off as a simplex search on the non-smooth maximum does)."""
    from scipy.optimize import least_squares, minimize

    sol = least_squares(lambda p: np.log(_model(p, x, h, h_ref) / ratio), np.array([1.0, 0.001]),
                        bounds=([0.0, 0.0], [100.0, 1.0]), method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)

    def residual(q):
        return np.log(ratio / _model(q[:2], x, h, h_ref))

    start = np.array([*sol.x, np.max(np.abs(residual(np.array([*sol.x, 0.0]))))])
    refined = minimize(lambda q: q[2], start, method="SLSQP", bounds=[(0.0, 100.0), (0.0, 1.0), (0.0, None)],
                       constraints=[{"type": "ineq", "fun": lambda q: q[2] - residual(q)},
                                    {"type": "ineq", "fun": lambda q: q[2] + residual(q)}],
                       options={"ftol": 1e-14, "maxiter": 1000})
    worst = float(np.max(np.abs(residual(refined.x))))
    if not refined.success or worst > start[2]:
        return sol.x, _model
    return refined.x[:2], _model


def _ratios(rows: list[dict], cases: dict, kappa: float, h_ref: float):
    """(rows kept, parameters, in-sample measured / predicted, each scene predicted from the others)."""
    rows = [r for r in rows if (r["scene"], r["case"]) in cases]
    if len(rows) < 3:
        raise ValueError(f"paper refit: needs at least 3 runs of the set's cases, got {len(rows)}")
    ratio, x, h = _x_and_h(rows, cases, kappa)
    p, model = _fit(ratio, x, h, h_ref)
    inside = ratio / model(p, x, h, h_ref)
    scenes = np.array([r["scene"] for r in rows])
    outside = np.empty_like(inside)
    for s in sorted(set(scenes)):
        held = scenes == s
        if held.all():
            outside[held] = np.nan
            continue
        q, _ = _fit(ratio[~held], x[~held], h[~held], h_ref)
        outside[held] = ratio[held] / model(q, x[held], h[held], h_ref)
    return rows, p, inside, outside


def refit(rows: list[dict], cases: dict, kappa: float, h_ref: float) -> dict:
    """build_cost and thickness_cost from paper_cost_check.csv rows; ``cases`` maps (scene, case)
    to the set's :class:`analysis.scenes.Case`."""
    rows, p, inside, outside = _ratios(rows, cases, kappa, h_ref)
    return {"build_cost": float(p[0]), "thickness_cost_per_d": float(p[1]), "thickness_ref_d": float(h_ref),
            "n_paper_runs": len(rows),
            "paper_measured_over_predicted": [float(inside.min()), float(inside.max())],
            "paper_within_15pct": int(np.sum(np.abs(inside - 1.0) <= 0.15)),
            "paper_leave_one_scene_out": [float(np.nanmin(outside)), float(np.nanmax(outside))],
            "paper_source": "results/paper_cost_check.csv (loop time of every flow run of make paper)",
            "paper_machine": str(rows[0].get("machine", ""))}


FIT_COLUMNS = ["scene", "case", "h_d", "width_d", "simulated_s", "loop_s", "predicted_s", "ratio", "ratio_loso",
               "within_15pct"]


def fit_rows(rows: list[dict], cases: dict, kappa: float, h_ref: float) -> list[dict]:
    """Measured / predicted loop time of every run of the set by the refitted model (``ratio``; the
    model analysis.dem.cost uses, at the skin the set ran with) and with the run's scene left out of
    the fit (``ratio_loso``)."""
    rows, _, inside, outside = _ratios(rows, cases, kappa, h_ref)
    out = []
    for r, a, b in zip(rows, inside, outside):
        loop = num(r["loop_s"])
        out.append({"scene": r["scene"], "case": r["case"], "h_d": num(r["h_d"]), "width_d": num(r["width_d"]),
                    "simulated_s": num(r["simulated_s"]), "loop_s": loop, "predicted_s": loop / a, "ratio": a,
                    "ratio_loso": b, "within_15pct": bool(abs(a - 1.0) <= 0.15)})
    return out


def paper_cost_fit_csv(check, model, configs, csv, log=None) -> None:
    """Snakemake step: results/paper_cost_fit.csv (the measured / predicted table of the refit)."""
    import json
    from pathlib import Path

    from analysis.scenes import cases_from_config, load_config

    from lrobench.tables import read_csv, write_csv

    speed = json.loads(Path(model).read_text())["speed"]
    cases = {(c.scene, c.name): c for c in cases_from_config(load_config(*configs))}
    write_csv(csv, fit_rows(read_csv(check), cases, speed["builds_per_surface_step"], speed["thickness_ref_d"]),
              FIT_COLUMNS)
