"""Figure 5 of Parez & Aharonov (2015), paired: flat-plane distance against exit energy, the
flat-plane model started from each DEM case's own exit state (``analysis.science.paired``).

Panel (a), log-log: L̄_COM against eps/(mu0 g) with eps the DEM's exit energy: DEM ensemble points (mean ±
t interval, seed range; colour = h/h_thr, marker = theta, no text per point), the Eq. 19 line with its
band, and the solver (x) and Eq. 18 (+) started from the DEM's own exit state, drawn at the DEM's
energy (the same state): the vertical gap between a DEM point and its model markers is the
flat-plane error alone.  The slope-phase error (DEM exit
energy against the exact slope theory's) is a column of the tables.
Panel (d): Eqs. 20-21 without theta, (L_COM tan(theta)/H_COM - 1)/(tan(theta)/mu0 - 1) against h/h_thr,
with Eq. 20's 0.98 min(1, (h/h_thr)^3) and the solver of the same case (``reduced_runout``).
Panel (c): the peak slope v_COM over Eq. 25 (one-mode 1.25) against h/h_thr, with the exact slope
theory of the same case and the t_s << T limit of the full series (sqrt 2 / 1.25).
Panel (b): L̄_COM / Eq. 19 against the exit inertial number I_exit (the paper states Eq. 19 as a
bound the DEM falls further short of as the shear rate grows), with Eq. 19 at the total exit
energy (filled) and at the mean-flow energy of the paired exit profile (open), and the paired
solver's ratio (crosses).
"""
from __future__ import annotations

import math

import matplotlib.pyplot as plt
import matplotlib.ticker as mticker
import numpy as np

import theory
from analysis.science import compare, compare_runout, ensemble, paired
from analysis.science.models import as_model, flowing_thickness
from analysis.science.tables import plus_minus, write_table

FIG5_ENSEMBLE_KEYS = ("dem_L_flat", "dem_eps", "x_measured", "dem_v_exit", "dem_v_peak",
                      "ratio_dem_eq19_measured_eps", "ratio_dem_eq18", "ratio_dem_solver_L_flat",
                      "ratio_vexit_eq25_one_mode", "ratio_vexit_eq25_plug", "ratio_vpeak_eq25_one_mode",
                      "ratio_vpeak_eq25_plug", "ratio_vexit_eq11", "dem_t_switch", "paired_solver_L_flat",
                      "paired_eq18", "ratio_dem_paired_solver", "ratio_dem_paired_eq18", "flat_error_solver",
                      "flat_error_eq18", "slope_error_eps", "slope_error_v_exit", "I_exit", "paired_eps_mean_flow",
                      "ratio_dem_eq19_mean_flow", "fluctuation_share", "paired_shape_spread",
                      "flat_error_solver_alt_shape", "eq20_reduced")
FIG5_MEANS = ("eq18", "eq19_pred_eps", "solver_L_flat", "v_exit_eq25_one_mode", "v_exit_eq25_plug", "v_exit_eq11",
              "eq18_sd", "eq19_measured_eps_sd", "solver_eps", "solver_v_exit", "eps_pred", "exact_eps",
              "exact_v_exit", "exact_t_s", "h_flow", "d", "g", "t_s_eq12", "h_thr_ratio",
              "ratio_exact_vexit_eq25_one_mode", "eq20_reduced_solver")
FIG5_NOTES = [
    "Figure 5 ensemble, paired: one row per (scene, h, θ, H_COM, d, g), seeds pooled (n_seeds); *_mean ± *_sem "
    "over seeds; *_resolved = t sem.",
    ensemble.T_INTERVAL_NOTE,
    "L_flat = x_COM(stop) − x_COM(switch) and ε = ke at the switch (total kinetic energy per unit mass, "
    "fluctuations included), from the exact switch/stop states (file attributes) when present (switch_source).",
    "Paired (analysis.science.paired): the flat-plane model (solver and Eq. 18, paper's law: no slip) started from "
    "each case's own exit state: its exit v_COM, with the DEM exit profile where profiles.h5 exists, else the exact "
    "slope theory's exit shape (figures' slip law; paired_source); paired_shape_spread: the change with the paper's "
    "law's more sheared shape, the part of the flat error the unknown shape leaves open (flat_error_solver_alt_shape: "
    "the flat error with that shape, in brackets in the Markdown); fluctuation_share < 0 flags a shape holding "
    "more energy than the DEM's exit; flat_error_<model> = L_flat(DEM)/L_flat(model) − 1 is the "
    "flat-plane error alone; slope_error_eps = ε(DEM)/ε(exact slope theory from rest, figures' slip law) − 1 "
    "is the slope-phase error.  I_exit = (5/2) v_exit d/(h_flow^{3/2} √(ν g cos θ)).",
    "Eq. 25 with both prefactors: one_mode = 3κ₁/(2√5) = 1.25 (the paper), plug = √2 (t_s ≪ T of the full series).",
]
FIG5_COLUMNS = ("scene", "group", "case", "seed", "theta", "H_com", "h_d", "h_flow", "d", "g", "dem_switch_source",
                "dem_eps", "eps_pred", "solver_eps", "exact_eps", "dem_L_flat", "eq19_measured_eps",
                "eq19_measured_eps_sd", "eq19_pred_eps", "eq18", "eq18_sd", "solver_L_flat", "paired_source",
                "paired_scale", "paired_eps_mean_flow", "paired_eq18", "paired_solver_L_flat",
                "paired_alt_source", "paired_solver_L_flat_alt_shape", "paired_shape_spread",
                "flat_error_solver_alt_shape",
                "ratio_dem_eq19_measured_eps", "ratio_dem_eq19_mean_flow", "ratio_dem_eq19_pred_eps",
                "ratio_dem_eq18", "ratio_dem_solver_L_flat", "ratio_dem_paired_solver", "ratio_dem_paired_eq18",
                "flat_error_solver", "flat_error_eq18", "slope_error_eps", "slope_error_v_exit", "fluctuation_share",
                "I_exit", "h_thr_ratio", "eq20_reduced", "eq20_reduced_solver", "dem_v_exit", "dem_v_peak", "exact_v_exit", "solver_v_exit", "v_exit_eq11",
                "v_exit_eq25_one_mode", "v_exit_eq25_plug", "ratio_vexit_eq11", "ratio_vexit_eq25_one_mode",
                "ratio_vexit_eq25_plug", "ratio_vpeak_eq25_one_mode", "ratio_vpeak_eq25_plug",
                "ratio_exact_vexit_eq25_one_mode", "dem_t_switch",
                "exact_t_s", "t_s_eq12", "note")
FIG5_RUNOUT_NOTES = [
    "Figure 5, one row per case (seed).  L_flat = x_COM(stop) − x_COM(switch), ε = ke at the switch "
    "(dem_switch_source: file attributes = the exact switch state, series = the last slope sample).",
    "paired_*: the flat-plane model from this case's own exit state (FIG5 ensemble notes); flat_error = "
    "L_flat(DEM)/L_flat(paired model) − 1; slope_error_eps = ε(DEM)/ε(exact slope theory) − 1; eps_pred, eq18, "
    "solver_*: the paper's law from its own exit state (unpaired, for reference).",
    "Theory on h_flow = h ν_settled/ν; *_sd: 1σ from the calibrated covariance.  One seed per row: no interval.",
]
RUNOUT_MD = ("case", "dem_eps", "exact_eps", "slope_error_eps", "dem_L_flat", "paired_solver_L_flat",
             "flat_error_solver", "flat_error_eq18", "I_exit", "paired_source")


def reduced_runout(row, mu0) -> dict:
    """Eq. 20 in a form without theta: (L_COM tan(theta) / H_COM - 1) / (tan(theta)/mu0 - 1), which Eq. 20 puts
    at 0.98 min(1, (h/h_thr)^3) (0 for a layer that stops at the foot, 0.98 for h >> h_thr); ``eq20_reduced``
    from the DEM's L_COM = H_COM/tan(theta) + L̄_COM, ``eq20_reduced_solver`` from the solver's own runout."""
    t = math.tan(math.radians(float(row["theta"])))
    H = row.get("H_com")
    if H is None or not (t / mu0 - 1.0) > 0:
        return {"eq20_reduced": float("nan"), "eq20_reduced_solver": float("nan")}
    f = lambda L_flat: ((H / t + L_flat) * t / H - 1.0) / (t / mu0 - 1.0)  # noqa: E731
    return {"eq20_reduced": f(row["dem_L_flat"]), "eq20_reduced_solver": f(row.get("solver_L_flat", float("nan")))}


def fig5_ensemble(rows: list[dict], paper=None) -> list[dict]:
    """Figure 5's ensemble table from per-seed rows (``figure5``; module notes)."""
    out = []
    for g in ensemble.group(rows, attrs_of=lambda r: {**r, "scene": r.get("scene")}):
        r0 = g[0]
        row = {"scene": r0["scene"], "group": r0["group"], "theta": r0["theta"], "H_com": r0["H_com"],
               "h_d": r0["h_d"], "n_seeds": len(g), "seeds": " ".join(str(r.get("seed")) for r in g)}
        row.update(ensemble.summarize(g, FIG5_ENSEMBLE_KEYS, ranges=("dem_L_flat", "x_measured")))
        for k in FIG5_MEANS:
            vals = [float(r[k]) for r in g if r.get(k) is not None]
            row[k] = float(np.mean(vals)) if vals else float("nan")
        row["switch_source"] = ",".join(sorted({str(r.get("dem_switch_source")) for r in g}))
        row["paired_source"] = ",".join(sorted({str(r.get("paired_source", "")).split(" at t_s")[0] for r in g}))
        notes = list(dict.fromkeys(n for r in g for n in [str(r.get("note", ""))] if n))
        if len(g) < 2:
            notes.append("one seed: sem not resolved")
        row["note"] = "; ".join(notes)
        out.append(row)
    return out


def ensemble_md_rows(ens: list[dict]) -> list[dict]:
    """The reader's columns of ``fig5_ensemble.md``: values as 'mean ± t half-width'."""
    out = []
    for e in ens:
        pm = lambda k, fmt="{:.3g}": plus_minus(e.get(f"{k}_mean"), e.get(f"{k}_resolved"), fmt)  # noqa: E731
        out.append({"group": f"{e['scene']} {e['group']}", "n": e["n_seeds"], "ε DEM [J/kg]": pm("dem_eps"),
                    "ε exact slope [J/kg]": f"{e['exact_eps']:.3g}", "slope error ε": pm("slope_error_eps", "{:+.3f}"),
                    "L̄ DEM [m]": pm("dem_L_flat"), "L̄ paired solver [m]": pm("paired_solver_L_flat"),
                    "flat error (solver)": pm("flat_error_solver", "{:+.3f}")
                    + (f" (paper's shape: {e['flat_error_solver_alt_shape_mean']:+.3f})"
                       if math.isfinite(e.get("flat_error_solver_alt_shape_mean", float("nan"))) else ""),
                    "L̄/Eq. 19": pm("ratio_dem_eq19_measured_eps"), "I_exit": pm("I_exit", "{:.3g}")})
    return out


def _runout_bands(row, attrs, paper):
    """1σ of Eq. 18 and of Eq. 19 at the measured eps (linearised over the paper model's covariance)."""
    H, d, th, g = (compare._f(attrs, "H_com"), compare._f(attrs, "d"), compare._f(attrs, "theta"),
                   compare._f(attrs, "g", 9.81))
    out = {"eq18_sd": float("nan"), "eq19_measured_eps_sd": float("nan")}
    if H is None:
        return out
    try:
        b = paper.band(lambda r: float(theory.flat_distance(H, flowing_thickness(attrs, r.nu), d, th, r, g)))
        out["eq18_sd"] = float(b.sd)
    except ValueError:
        pass
    eps = row["dem_eps"]
    b = paper.band(lambda r: eps / (r.mu0 * g))
    out["eq19_measured_eps_sd"] = float(b.sd)
    return out


def _log_x(ax, x):
    """A log x axis around the points, ticks at 1, 2, 5 x 10^k (so that a narrow range still has labels)."""
    x = [v for v in x if math.isfinite(v) and v > 0]
    ax.set_xscale("log")
    if x:
        ax.set_xlim(min(x) / 1.6, max(x) * 1.6)
    ax.xaxis.set_major_locator(mticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(mticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(mticker.NullFormatter())


THETA_MARKERS = {17.0: "v", 19.0: "o", 21.0: "D", 23.0: "s", 25.0: "^"}


def _theta_marker(theta) -> str:
    """The marker of a slope angle in panel (a) (one per angle of the paper's 17-25 degrees; 'P' otherwise)."""
    return THETA_MARKERS.get(round(float(theta), 6), "P")


def _ratio_norm(values):
    """A log colour scale over the finite positive h/h_thr values (0.3-20 without any)."""
    from matplotlib.colors import LogNorm

    v = [x for x in values if math.isfinite(x) and x > 0]
    return LogNorm(vmin=min(v) / 1.1, vmax=max(v) * 1.1) if v else LogNorm(vmin=0.3, vmax=20.0)


def figure5(cases, rh, solver=True, slope_model=None, profiles=None):
    """Two panels (module docstring).  ``cases``: (com, attrs) per seed; ``rh``: the paper model;
    ``slope_model``: the law of the exact slope theory (default the paper's); ``profiles``:
    {(scene, case): profiles.h5 datasets} of the cases that have them.  Returns (fig, rows)."""
    from analysis.science.figure_style import _band, _footer, provenance

    paper = as_model(rh)
    r = paper.rheology()
    rows = []
    for com, attrs in cases:
        row = compare_runout.runout_comparison(com, attrs, r, solver=solver)
        row.update(_runout_bands(row, attrs, paper))
        # the material sweeps are part of the ensemble key (ensemble.GROUP_KEYS): without them the
        # seeds of d = 0.05 and d = 0.2 m would be pooled into one group
        row.update({k: attrs.get(k) for k in ("d", "g") if k not in row})
        prof = (profiles or {}).get((str(attrs.get("scene")), str(attrs.get("case"))))
        if solver:
            row.update(paired.paired_runout(com, attrs, paper, slope_model, prof))
        try:
            row["h_thr_ratio"] = row["h_flow"] / float(theory.threshold_thickness(row["H_com"], row["d"],
                                                                                 row["theta"], r))
        except (TypeError, ValueError):
            row["h_thr_ratio"] = float("nan")
        row["ratio_exact_vexit_eq25_one_mode"] = row.get("exact_v_exit", float("nan")) / row["v_exit_eq25_one_mode"]
        row.update(reduced_runout(row, r.mu0))
        rows.append(row)
    ens = fig5_ensemble(rows)
    fig, ((ax, bx), (cx, dx)) = plt.subplots(2, 2, figsize=(11.5, 10.0))
    mu0c = paper.params["mu0"]
    g = float(cases[0][1].get("g", 9.81)) if cases else 9.81
    xs = [x for x in [rr["x_measured"] for rr in rows] + [e["x_measured_min"] for e in ens]
          + [e["x_measured_max"] for e in ens] if math.isfinite(x) and x > 0]
    lo, hi = (min(xs) / 1.6, max(xs) * 1.6) if xs else (1e-2, 1.0)
    xg = np.logspace(math.log10(lo), math.log10(hi), 60)
    b19 = paper.band(lambda rr: xg * mu0c / rr.mu0)
    _band(ax, xg, b19, "k", "-", "Eq. 19: ε/(μ0 g) (band: σ of μ0)", lw=1.0)
    # no text per point (they overlap): colour = h/h_thr, marker = θ (legend), seed range as thin bars
    hx = [e["h_thr_ratio"] for e in ens]
    norm = _ratio_norm(hx)
    cmap = plt.cm.viridis
    for e in ens:
        col = cmap(norm(e["h_thr_ratio"])) if math.isfinite(e["h_thr_ratio"]) else "0.5"
        ax.plot([e["x_measured_min"], e["x_measured_max"]], [e["dem_L_flat_mean"]] * 2, "-", color=col, lw=0.6,
                alpha=0.6)
        ax.plot([e["x_measured_mean"]] * 2, [e["dem_L_flat_min"], e["dem_L_flat_max"]], "-", color=col, lw=0.6,
                alpha=0.6)
        ax.errorbar([e["x_measured_mean"]], [e["dem_L_flat_mean"]], xerr=[np.nan_to_num(e["x_measured_resolved"])],
                    yerr=[np.nan_to_num(e["dem_L_flat_resolved"])], fmt=_theta_marker(e["theta"]), ms=6, color=col,
                    mec="k", mew=0.4, elinewidth=0.8)
        if solver:
            ax.plot([e["x_measured_mean"]], [e["paired_solver_L_flat_mean"]], "x", color=col, ms=6)
            ax.plot([e["x_measured_mean"]], [e["paired_eq18_mean"]], "+", color=col, ms=6, mew=0.9)
    for th in sorted({float(e["theta"]) for e in ens}):
        ax.plot([], [], _theta_marker(th), color="0.6", mec="k", mew=0.4, label=f"DEM, θ = {th:g}° (95 % t interval)")
    if solver:
        ax.plot([], [], "x", color="0.3", label="solver from the DEM's own exit state (paired)")
        ax.plot([], [], "+", color="0.3", ms=6, label="Eq. 18 from the DEM's own exit state (paired)")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cax = ax.inset_axes([0.55, 0.07, 0.4, 0.03])  # inside the panel: no overlap with its neighbour
    cb = fig.colorbar(sm, cax=cax, orientation="horizontal")
    cb.set_label(r"colour: $h/h_{thr}$ (Eq. 15)", fontsize=7)
    cb.ax.tick_params(labelsize=6.5)
    cb.ax.xaxis.set_major_formatter(mticker.FormatStrFormatter("%g"))
    cb.ax.xaxis.set_minor_formatter(mticker.NullFormatter())
    _log_x(ax, [lo * 1.6, hi / 1.6])
    ax.set_yscale("log")
    ax.set_ylim(lo, hi)
    ax.yaxis.set_major_locator(mticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(mticker.FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(mticker.NullFormatter())
    ax.set_xlabel(r"$\epsilon_s^k / (\mu_0 g)$ [m]  (DEM exit energy)")
    ax.set_ylabel(r"$\bar L_{COM}$ [m]")
    ax.set_title("(a) Figure 5: distance on the flat plane, paired at the DEM's exit state", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left")
    ax.grid(alpha=0.3, which="both")
    Ix = [e["I_exit_mean"] for e in ens]
    bx.axhline(1.0, color="k", lw=0.8)
    bx.errorbar(Ix, [e["ratio_dem_eq19_measured_eps_mean"] for e in ens],
                yerr=[np.nan_to_num(e["ratio_dem_eq19_measured_eps_resolved"]) for e in ens], fmt="o", color="C0",
                label="DEM / Eq. 19 at the total exit energy")
    if solver:
        bx.plot(Ix, [e["ratio_dem_eq19_mean_flow_mean"] for e in ens], "o", mfc="none", color="C3",
                label="DEM / Eq. 19 at the mean-flow energy of the exit profile")
        bx.plot(Ix, [e["paired_solver_L_flat_mean"] / e["dem_L_flat_mean"] * e["ratio_dem_eq19_measured_eps_mean"]
                     for e in ens], "x", color="C2", label="paired solver / Eq. 19 at the total energy")
    _log_x(bx, Ix)
    bx.set_xlabel(r"exit inertial number $I_{exit}$")
    bx.set_ylabel(r"$\bar L_{COM}$ / Eq. 19")
    bx.set_title("(b) Eq. 19 as a bound against the exit shear rate", fontsize=9)
    bx.legend(fontsize=7, loc="best")
    bx.grid(alpha=0.3)
    cx.axhline(1.0, color="k", lw=0.8, label="Eq. 25, one mode (1.25)")
    cx.axhline(math.sqrt(2.0) / theory.eq25_prefactor(), color="k", ls="--", lw=0.8,
               label="t_s ≪ T limit of the full series (√2)")
    cx.errorbar(hx, [e["ratio_vpeak_eq25_one_mode_mean"] for e in ens],
                yerr=[np.nan_to_num(e["ratio_vpeak_eq25_one_mode_resolved"]) for e in ens], fmt="o", color="C0",
                label="DEM: peak v_COM / Eq. 25 (95 % t interval)")
    if solver:
        cx.plot(hx, [e["ratio_exact_vexit_eq25_one_mode"] for e in ens], "x", color="C2",
                label="exact slope theory (full series, same case)")
    _log_x(cx, hx)
    cx.set_xlabel(r"$h/h_{thr}$ (Eq. 15, paper's law)")
    cx.set_ylabel("v_COM at the foot / Eq. 25")
    cx.set_title("(c) Eq. 25 against h/h_thr (t_s ≪ T for h ≫ h_thr)", fontsize=9)
    cx.legend(fontsize=7, loc="best", framealpha=0.85)
    cx.grid(alpha=0.3)
    xg = np.logspace(np.log10(0.3), np.log10(20.0), 100)
    dx.plot(xg, theory.eq20_prefactor() * np.minimum(1.0, xg**3), "k-", lw=0.8,
            label="Eq. 20: 0.98 min(1, (h/h_thr)³)")
    dx.errorbar(hx, [e["eq20_reduced_mean"] for e in ens], yerr=[np.nan_to_num(e["eq20_reduced_resolved"]) for e in ens],
                fmt="o", color="C0", label="DEM (95 % t interval)")
    if solver:
        dx.plot(hx, [e["eq20_reduced_solver"] for e in ens], "x", color="C2", label="solver (own exit), same case")
    _log_x(dx, hx)
    dx.set_yscale("log")
    dx.yaxis.set_major_formatter(mticker.FormatStrFormatter("%g"))
    dx.set_xlabel(r"$h/h_{thr}$ (Eq. 15, paper's law)")
    dx.set_ylabel(r"$(L_{COM}\tan\theta/H_{COM} - 1)/(\tan\theta/\mu_0 - 1)$")
    dx.set_title("(d) Eqs. 20-21: from H/tan θ (thin) to H/μ0 (thick)", fontsize=9)
    dx.legend(fontsize=7, loc="best", framealpha=0.85)
    dx.grid(alpha=0.3, which="both")
    fig.subplots_adjust(bottom=0.12, wspace=0.28, hspace=0.3)
    srcs = ",".join(sorted({str(rr["dem_switch_source"]) for rr in rows}))
    _footer(fig, provenance([a for _, a in cases]) + f"\nDEM ε = KE per unit mass at the switch (includes "
            f"fluctuations), switch state from the {srcs}; g = {g:g}; exit profile: "
            + ", ".join(sorted({e["paired_source"] for e in ens})), [paper], width=170)
    return fig, rows


def make_figure5(com_paths, rheology_path, figure_path, csv_path, md_path, ensemble_csv=None, ensemble_md=None,
                 profile_paths=()):
    """Figure 5 and its tables (workflow rule ``fig5``); ``profile_paths``: profiles.h5 of the cases that
    have them (matched to the COM files by scene and case)."""
    from analysis.post.h5io import read
    from analysis.science.models import PAPER, SLIP, figure_slip_model, load_models

    models = load_models(rheology_path)
    paper, slope = models[PAPER], models.get(figure_slip_model(rheology_path), models.get(SLIP))
    profiles = {}
    for p in profile_paths or ():
        prof, a = read(p)
        profiles[(str(a.get("scene")), str(a.get("case")))] = prof
    fig, rows = figure5([read(p) for p in com_paths], paper, slope_model=slope, profiles=profiles)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    table = [{k: r.get(k) for k in FIG5_COLUMNS} for r in rows]
    write_table(table, csv_path, md_path, notes=FIG5_RUNOUT_NOTES + [f"Exact slope theory: {slope.name}."],
                md_columns=RUNOUT_MD)
    ens = fig5_ensemble(rows)
    if ensemble_csv is not None or ensemble_md is not None:
        write_table(ens, ensemble_csv, ensemble_md, notes=FIG5_NOTES + [f"Exact slope theory: {slope.name}."],
                    md_rows=ensemble_md_rows(ens))
    for r in table:
        print(r)
    return table, ens
