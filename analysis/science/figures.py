"""Figures 3-5 of Parez & Aharonov (2015) and the calibration figure, DEM against theory.

Each figure function takes loaded data (``analysis.post.h5io.read``) and a model
(``analysis.science.models.Model``: parameters + covariance; a bare ``theory.Rheology`` is
accepted and drawn without a band) and returns a matplotlib Figure whose footer names the
scene, fidelity, seeds and numerics that produced it (from the HDF5 attributes).  Nothing here
reads the config.

Conventions in every figure:

* DEM cases are pooled over seeds (``analysis.science.ensemble``): a curve is the ensemble mean
  (line), mean +- sem (dark band) and the seed range min-max (light band); a point of Figure 5 is
  the mean with its 95 % Student-t interval (and a thin seed-range bar).  One seed: no band ("not
  resolved").  Tables give the Student-t half-widths (``*_resolved``).
* Theory curves carry the 1-sigma band of the calibrated parameters' covariance
  (``analysis.science.bands.theory_band``, linearised).
* The paper's law (no basal slip) is the default model; Figure 3 and the calibration figure also
  draw the laws with basal slip: one constant slip length (``slip``) and a slip length proportional
  to the flowing thickness (``slip_proportional``, a constant slip share).  Figure 3's "slip" curve
  and error column is the slip law with the lower chi^2/dof in the calibration (``figure_slip_model``
  of rheology.json); the other slip law is drawn thin and compared in its own columns.
"""
from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

import theory
from analysis.science import ensemble
from analysis.science.figure_style import _band, _footer, provenance  # noqa: F401  (re-exported)
from analysis.science.figure_style import _dem_curve, _load, _model_pair, _models  # noqa: F401  (re-exported)
from analysis.science.figure_style import _slip_choice, _slip_models, group_attrs  # noqa: F401  (re-exported)
from analysis.science.models import PAPER, SLIP, SLIP_PROP
from analysis.science.tables import write_table


# ----------------------------------------------------------------------------- calibration figure
def figure_mu_of_I(cal, cases, check_rows=None):
    """Three panels: (a) mu(I): bulk points, group means, Eq. 5 with its band, saturating law;
    (b) steady profiles against height above the base: DEM group means vs the paper's law and the
    two slip laws (constant ℓ dash-dotted, ℓ ∝ h_flow dotted; bands); (c) the calibration check:
    model / DEM - 1 of the steady v_COM for the three models, held-out flows open, +-5 % shaded."""
    from analysis.science.calibration import calibration_check, mu_saturating

    if check_rows is None:
        check_rows, _ = calibration_check(cal, cases, [c.get("in_fit", True) for c in cal.cases])
    paper = cal.models[PAPER]
    slipm = cal.models.get(SLIP)
    propm = cal.models.get(SLIP_PROP)
    chosen = getattr(cal, "slip_model", SLIP)
    fig, axs = plt.subplots(1, 3, figsize=(13.5, 4.8))
    ax = axs[0]
    groups = ensemble.group(cases, attrs_of=lambda c: c.attrs)
    groups.sort(key=lambda g: (g[0].scene, g[0].theta, g[0].h))
    colors = plt.cm.coolwarm(np.linspace(0, 1, max(len(groups), 1)))
    in_fit = {r["case"] if not r.get("scene") else (r["scene"], r["case"]): r.get("in_fit", True) for r in cal.cases}
    Imax = 0.0
    for g, col in zip(groups, colors):
        c0 = g[0]
        fit = in_fit.get((c0.scene, c0.case), in_fit.get(c0.case, True))
        mu = math.tan(math.radians(c0.theta))
        for c in g:
            Ib = c.I[c.bulk]
            Imax = max(Imax, float(np.nanmax(Ib)))
            ax.plot(Ib, c.mu[c.bulk], ".", color=col, ms=3, alpha=0.5)
        s = ensemble.mean_sem([c.I_mean for c in g])
        te = [c.I_err for c in g]
        err = s["sem"] if math.isfinite(s["sem"]) else (te[0] if math.isfinite(te[0]) else 0.0)
        ax.errorbar([s["mean"]], [mu], xerr=[err], fmt="o" if fit else "D", ms=7, mec="k",
                    color=col if fit else "none", ecolor=col,
                    label=f"θ = {c0.theta:g}°, h = {c0.h_d:g} d, {len(g)} seed{'s' if len(g) > 1 else ''}"
                          + ("" if fit else " (held out)"))
    Ig = np.linspace(0, 1.3 * Imax, 120)
    b = paper.band(lambda r: r.mu0 + r.beta * Ig)
    e = paper.errors
    corr = cal.linear.get("corr_mu0_beta", float("nan"))
    _band(ax, Ig, b, "k", "-", f"Eq. 5 (both models):\nμ0 = {cal.mu0:.4g} ± {e['mu0']:.2g}, "
          f"β = {cal.beta:.3g} ± {e['beta']:.2g}\n(corr {corr:.2f})")
    s = cal.saturating
    if s.get("ok"):
        Ip = Ig[Ig > 0]
        ax.plot(Ip, mu_saturating(Ip, s["mu_s"], s["mu_2"], s["I0"]), "--", color="0.4",
                label=f"saturating: μs = {s['mu_s']:.3f},\nμ2 = {s['mu_2']:.2f}, I0 = {s['I0']:.2g}")
    ax.set_xlabel("I (Eq. 4)")
    ax.set_ylabel(r"μ = τ/N (= tan θ)")
    ax.set_xlim(0, 1.3 * Imax)
    ax.set_title(f"(a) μ(I), bulk: {cal.settings['n_top_d']:g} d below the surface to "
                 f"{cal.settings['n_base_d']:g} d above the base", fontsize=8.5)
    ax.legend(fontsize=5.5, loc="lower right", framealpha=0.85)
    ax.grid(alpha=0.3)
    # (b) profiles against the height above the base
    ax = axs[1]
    for g, col in zip(groups, colors):
        c0 = g[0]
        z = (c0.h - c0.y) / c0.d
        V = np.array([c.v for c in g])
        m = V.mean(axis=0)
        ok = (c0.nu > 0.25 * c0.nu_mean) & (z > 0)
        ax.plot(m[ok], z[ok], "-", color=col, lw=1.3)
        if len(g) > 1:
            se = V.std(axis=0, ddof=1) / math.sqrt(len(g))
            ax.fill_betweenx(z[ok], (m - se)[ok], (m + se)[ok], color=col, alpha=0.3, lw=0)
        mh = float(np.mean([c.mass_h for c in g]))
        g_ = float(c0.attrs.get("g", 9.81))

        def prof(r, c0=c0, mh=mh, g_=g_):
            hf = mh / r.nu
            zz = np.linspace(0.0, hf, 80)
            return theory.steady_profile(hf - zz, hf, c0.d, c0.theta, r, g_)

        for model, style in ((paper, "--"), (slipm, "-."), (propm, ":")):
            if model is None:
                continue
            try:
                bb = model.band(prof, mass_h=mh, d=c0.d)
            except ValueError:
                continue
            hf = mh / model.params["nu"]
            _band(ax, np.linspace(0.0, hf, 80) / c0.d, bb, col, style, horizontal=True, lw=1.0)
    ax.plot([], [], "k-", label="DEM (mean over seeds)")
    ax.plot([], [], "k--", label="paper's law (no slip)")
    star = {SLIP: "", SLIP_PROP: ""}
    star[chosen] = " (figures)"
    if slipm is not None:
        ax.plot([], [], "k-.", label=f"with slip, ℓ = {slipm.params['slip_length_d']:.2f} "
                                     f"± {slipm.errors['slip_length_d']:.2f} d{star[SLIP]}")
    if propm is not None:
        ax.plot([], [], "k:", label=f"with slip ∝ h_flow, λ = ℓ/h_flow = {propm.params['slip_ratio']:.3f} "
                                    f"± {propm.errors['slip_ratio']:.3f}{star[SLIP_PROP]}")
    ax.set_xlabel("v [m/s]")
    ax.set_ylabel("height above the base [d]")
    ax.set_ylim(bottom=0)
    ax.set_xlim(left=0)
    ax.set_title("(b) steady profiles (theory on h_flow)", fontsize=8.5)
    ax.legend(fontsize=6.5, loc="upper left")
    ax.grid(alpha=0.3)
    # (c) calibration check
    ax = axs[2]
    aim = 0.05
    ax.axhspan(-100 * aim, 100 * aim, color="0.9")
    ax.axhline(0, color="0.5", lw=0.8)
    for k, rr in enumerate(check_rows):
        for name, mk, col, dx in ((PAPER, "s", "C1", -0.18), (SLIP, "o", "C0", 0.0), (SLIP_PROP, "^", "C2", 0.18)):
            key = f"err_{name}"
            if key not in rr:
                continue
            vd = rr["v_com_dem_mean"]
            sd_m = rr.get(f"v_model_{name}_sd", float("nan"))
            sem = rr["v_com_dem_sem"] if math.isfinite(rr["v_com_dem_sem"]) else rr["v_com_dem_time_sem"]
            rel_err = math.hypot(np.nan_to_num(sd_m) / vd, np.nan_to_num(sem) * rr[f"v_model_{name}"] / vd**2)
            ax.errorbar([k + dx], [100 * rr[key]], yerr=[100 * rel_err], fmt=mk, color=col,
                        mfc=col if rr["in_fit"] else "none", ms=6,
                        label=({PAPER: "paper's law", SLIP: "slip, constant ℓ" + star[SLIP],
                                SLIP_PROP: "slip, ℓ ∝ h_flow" + star[SLIP_PROP]}[name] if k == 0 else None))
    ax.set_xticks(range(len(check_rows)))
    ax.set_xticklabels([f"{rr['group']}" + ("" if rr["in_fit"] else "\n(held out)") for rr in check_rows],
                       rotation=45, ha="right", fontsize=6.5)
    ax.set_ylabel(r"steady $v_{COM}$: model / DEM − 1 [%]")
    ax.set_title(f"(c) calibration check (grey: ±{100 * aim:g} %; open: held out)", fontsize=8.5)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.3, wspace=0.3)
    _footer(fig, provenance([c.attrs for c in cases]) + f"; ν_flow = {cal.nu:.4g} ± {cal.nu_err:.2g}; "
            f"slip: {cal.slip.get('verdict', '')}; ℓ ∝ h_flow: {cal.slip.get('verdict_proportional', '')}; "
            f"figures use {chosen}", [paper, slipm, propm], width=200)
    return fig


# ----------------------------------------------------------------------------- file-level entry points
# the reader's columns of calibration_check.md (the CSV keeps every column; those absent are skipped)
CHECK_MD = ("group", "in_fit", "n_seeds", "h_flow_d", "v_com_dem_mean", "v_com_dem_resolved", "err_paper", "err_slip",
            "err_slip_proportional", "within_aim_slip")

def make_calibration(com_paths, profile_paths, json_path, figure_path, table_path=None, in_fit=None,
                     ensemble_csv=None, check_csv=None, check_md=None, slip_velocity="apparent"):
    """Calibrate from steady cases; write rheology.json, the calibration figure, the per-case table
    (``table_path``), the per-group ensemble table and the calibration check (csv + md).

    ``in_fit``: one flag per case (False = held out of the fit, still checked); default all True.
    """
    import json

    from analysis.science import calibration as cal_mod

    flags = None if in_fit is None else [bool(f) for f in in_fit]
    cal, cases = cal_mod.calibrate_files(list(zip(com_paths, profile_paths)), in_fit=flags,
                                         slip_velocity=slip_velocity)
    rows, summary = cal_mod.calibration_check(cal, cases, flags)
    j = cal.to_json()
    j["check"] = cal_mod._clean(summary)
    with open(json_path, "w") as fh:
        json.dump(j, fh, indent=2)
    fig = figure_mu_of_I(cal, cases, rows)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    if table_path is not None:
        write_table(cal.cases, csv_path=table_path)
    if ensemble_csv is not None:
        write_table(cal.groups, csv_path=ensemble_csv)
    notes = cal_mod.CHECK_NOTES + cal_mod.check_summary_lines(summary) + cal_mod.slip_lines(cal)
    if check_csv is not None or check_md is not None:
        write_table(rows, check_csv, check_md, notes=notes, md_columns=CHECK_MD)
    print(json.dumps({k: getattr(cal, k) for k in ("mu0", "mu0_err", "beta", "beta_err", "nu", "nu_err")}))
    print(json.dumps({"slip_length_d": cal.models[SLIP].params["slip_length_d"],
                      "slip_length_d_err": cal.models[SLIP].errors["slip_length_d"],
                      "slip_ratio": cal.models[SLIP_PROP].params["slip_ratio"],
                      "slip_ratio_err": cal.models[SLIP_PROP].errors["slip_ratio"],
                      "figure_slip_model": cal.slip_model, **cal_mod._clean(summary)}))
    return cal




# Figures 3-5 live in their own modules; their names are re-exported here (figures.figure3, ...).
from analysis.science.figure3 import *  # noqa: E402,F401,F403
from analysis.science.figure3 import FIG3_ENSEMBLE_KEYS, FIG3_ERROR_NOTES, FIG3_NOTES, STARTUP_NAMES  # noqa: E402,F401
from analysis.science.figure4 import *  # noqa: E402,F401,F403
from analysis.science.figure4 import FIG4_NOTES  # noqa: E402,F401
from analysis.science.figure5 import (  # noqa: E402,F401
    FIG5_COLUMNS, FIG5_ENSEMBLE_KEYS, FIG5_NOTES, FIG5_RUNOUT_NOTES, fig5_ensemble, figure5, make_figure5)
