"""Calibration check: steady v_COM of every steady flow, DEM against the calibrated models."""
from __future__ import annotations

import math

import numpy as np

from analysis.science import ensemble
from analysis.science.models import (SLIP, SLIP_PROP, slip_share)
from analysis.science.calibration.calibrate import Calibration, group_rows
from analysis.science.calibration.measure import AIM_REL, SteadyCase

CHECK_NOTES = [
    "Calibration check: steady v_COM of every steady flow, DEM against the calibrated models.",
    "DEM: v_com_dem_mean ± v_com_dem_sem = mean ± standard error over seeds of each seed's mean v_COM over its "
    "steady window (sem = NaN with one seed: not resolved); v_com_dem_time_sem = block standard error within "
    "the window (5 blocks), combined over seeds; resolved = t sem over seeds (Student-t, 95 %, n − 1 "
    "degrees of freedom: ``ensemble.t_halfwidth``).",
    "Models: theory.steady_com_velocity(h_flow, d, theta) with h_flow = h nu_settled / nu_flow; *_sd = "
    "1-sigma band from the full parameter covariance (linearised), in quadrature with the fit-form spread "
    "when the model knows its other form of mu(I) (Model.band); err_* = v_model / v_DEM - 1 (signed).",
    "paper = mu(I), no slip (the default model); slip = mu(I) + Navier slip, one constant slip length ℓ fitted "
    "to the apparent slip; slip_proportional = mu(I) + Navier slip with ℓ = λ h_flow (one λ, i.e. one slip "
    "share u_slip/v_COM = 5λ/(2+5λ)) fitted to the same apparent slip with the same weights, each flow's "
    "theory with slip_length_d = λ h_flow / d; slip_first_layer = constant ℓ fitted to the first grain layer's "
    "velocity.",
    "Slip share: u_first_over_vcom = velocity of the lowest flowing bin / v_COM, u_app_over_vcom = bulk profile "
    "extrapolated to the base / v_COM, u_slip_over_vcom_constant_ell = 5 lambda / (2 + 5 lambda), lambda = "
    "ell / h_flow, what one constant slip length predicts; u_slip_over_vcom_proportional = the one share of "
    "slip_proportional.",
    "within_aim_<model>: |err| within the aim; the aims are tested with the slip model of the figures (the "
    "lower χ²/dof of the two slip laws fitted to the apparent slip, line below).",
]
AIM_SLIP_MODELS = (SLIP, SLIP_PROP)  # the slip laws fitted to the same slip velocity (the aims' candidates)


def calibration_check(cal: Calibration, cases: list[SteadyCase], in_fit=None, aim=AIM_REL) -> tuple[list, dict]:
    """Per steady group (seeds pooled): DEM v_COM against every model (rows) and the aims (summary dict).

    The aims: the model with slip (``cal.slip_model``, the slip law of the figures) reproduces the
    steady v_COM of every flow in the fit within ``aim`` (relative), and of every held-out flow
    within ``aim``.  The summary gives the largest |error| of every model
    (``fit_max_abs_err_<model>``, ``holdout_max_abs_err_<model>``), except that ``..._slip`` is the
    figures' slip model (the aims') and the constant-ℓ model ``slip`` is ``..._slip_constant``, and
    whether each slip law meets the aims (``fit_aim_met_<model>``, ``holdout_aim_met_<model>``).
    """
    import theory

    in_fit = [True] * len(cases) if in_fit is None else list(in_fit)
    chosen = getattr(cal, "slip_model", SLIP) or SLIP
    rows = []
    for gr, g in zip(group_rows(cases, in_fit), ensemble.group(cases, attrs_of=lambda c: c.attrs)):
        c0 = g[0]
        mh = float(np.mean([c.mass_h for c in g]))
        gg = float(c0.attrs.get("g", 9.81))
        v = ensemble.mean_sem([c.v_com_final for c in g])
        ts = [c.v_com_time_sem for c in g]
        tsem = float(math.sqrt(np.sum(np.square(ts))) / len(ts)) if np.all(np.isfinite(ts)) else float("nan")
        hf_d = mh / cal.nu / c0.d
        lam = cal.models[SLIP].params["slip_length_d"] / hf_d if SLIP in cal.models else float("nan")
        lam_p = cal.models[SLIP_PROP].params["slip_ratio"] if SLIP_PROP in cal.models else float("nan")
        r = {"scene": gr["scene"], "group": gr["group"], "h_d": c0.h_d, "theta": c0.theta, "in_fit": gr["in_fit"],
             "n_seeds": v["n"], "h_flow_d": hf_d, "v_com_dem_mean": v["mean"],
             "v_com_dem_sem": v["sem"], "v_com_dem_time_sem": tsem,
             "v_com_dem_resolved": ensemble.t_halfwidth(v["sem"], v["n"]),
             "u_first_over_vcom": gr["u_first_over_vcom_mean"], "u_app_over_vcom": gr["u_app_over_vcom_mean"],
             "u_slip_over_vcom_constant_ell": 5 * lam / (2 + 5 * lam),
             "u_slip_over_vcom_proportional": slip_share(lam_p)}
        notes = []
        for name, m in cal.models.items():
            def fn(rh, c0=c0, mh=mh, gg=gg):
                return theory.steady_com_velocity(mh / rh.nu, c0.d, c0.theta, rh, gg)
            try:
                b = m.band(fn, mass_h=mh, d=c0.d)
                vm, sd = float(b.central), float(b.sd)
            except ValueError as exc:
                vm, sd = float("nan"), float("nan")
                notes.append(f"{name}: {exc}")
            r[f"v_model_{name}"] = vm
            r[f"v_model_{name}_sd"] = sd
            r[f"err_{name}"] = vm / v["mean"] - 1.0 if v["mean"] else float("nan")
        for name in AIM_SLIP_MODELS:
            e = r.get(f"err_{name}", float("nan"))
            r[f"within_aim_{name}"] = bool(abs(e) <= aim) if math.isfinite(e) else False
        if v["n"] < 2:
            notes.append("one seed: sem not resolved")
        r["note"] = "; ".join(notes)
        rows.append(r)
    fit_rows = [r for r in rows if r["in_fit"]]
    held = [r for r in rows if not r["in_fit"]]

    def worst(rs, key):
        vals = [abs(r[key]) for r in rs if key in r and math.isfinite(r[key])]
        return max(vals) if vals else float("nan")

    def met(rs, name):
        return bool(rs) and all(r.get(f"within_aim_{name}", False) for r in rs)

    summary = {"aim_rel": aim, "slip_model": chosen}
    for name in cal.models:
        summary[f"fit_max_abs_err_{name}"] = worst(fit_rows, f"err_{name}")
        summary[f"holdout_max_abs_err_{name}"] = worst(held, f"err_{name}")
    # "..._slip" = the figures' slip model (the aims); the constant-ℓ model "slip" is "..._slip_constant"
    summary.update({"fit_aim_met": met(fit_rows, chosen), "holdout_aim_met": (met(held, chosen) if held else None),
                    "n_fit_groups": len(fit_rows), "n_holdout_groups": len(held)})
    summary["fit_max_abs_err_slip"] = worst(fit_rows, f"err_{chosen}")
    summary["holdout_max_abs_err_slip"] = worst(held, f"err_{chosen}")
    summary["fit_max_abs_err_slip_constant"] = worst(fit_rows, f"err_{SLIP}")
    summary["holdout_max_abs_err_slip_constant"] = worst(held, f"err_{SLIP}")
    for name in AIM_SLIP_MODELS:
        if name in cal.models:
            summary[f"fit_aim_met_{name}"] = met(fit_rows, name)
            summary[f"holdout_aim_met_{name}"] = met(held, name) if held else None
    return rows, summary


def _slip_text(name) -> str:
    return {SLIP: "constant ℓ", SLIP_PROP: "ℓ ∝ h_flow"}.get(name, name)


def check_summary_lines(summary: dict) -> list[str]:
    """The Aim 1 / Aim 2 lines of the calibration check (the slip model of the figures, then the others)."""
    a = 100 * summary["aim_rel"]
    chosen = summary.get("slip_model", SLIP)
    others = [n for n in AIM_SLIP_MODELS if n != chosen and f"fit_max_abs_err_{n}" in summary]

    def model_err(prefix, n):
        # "<prefix>_max_abs_err_slip" is the figures' slip model; the constant-ℓ model is "..._slip_constant"
        return summary[f"{prefix}_max_abs_err_slip_constant" if n == SLIP else f"{prefix}_max_abs_err_{n}"]

    def errs(prefix):
        txt = (f"largest |error| {100 * summary[f'{prefix}_max_abs_err_slip']:.1f} % with slip "
               f"({chosen}, {_slip_text(chosen)}, the figures' slip model)")
        for n in others:
            txt += f", {100 * model_err(prefix, n):.1f} % with {n} ({_slip_text(n)})"
        return txt + f", {100 * summary[f'{prefix}_max_abs_err_paper']:.1f} % without."

    def other_met(prefix):
        parts = []
        own = summary.get(f"{prefix}_aim_met")
        for n in others:
            m = summary.get(f"{prefix}_aim_met_{n}")
            if m is not None:
                parts.append(f"{n} ({_slip_text(n)}) would have {'met' if m else 'missed'} it"
                             + (" too" if m == own else ""))
        return (" (" + "; ".join(parts) + ")") if parts else ""

    lines = [f"Aim 1 (flows in the fit, model with slip within {a:g} %): "
             + ("met" if summary["fit_aim_met"] else "missed") + other_met("fit") + "; " + errs("fit")]
    if summary["holdout_aim_met"] is None:
        lines.append(f"Aim 2 (a flow the calibration has not seen, within {a:g} %): not tested, no held-out flow "
                     "(add a scene named `steady_holdout`).")
    else:
        lines.append(f"Aim 2 (held-out flows, model with slip within {a:g} %): "
                     + ("met" if summary["holdout_aim_met"] else "missed") + other_met("holdout") + "; "
                     + errs("holdout"))
    return lines
