"""Finite slides: ensembles over seeds, the runout decomposition against the 2-D Eqs. 22-24.

Every length is in grain diameters d and every energy per unit mass in g d in the tables.
Statistics: mean +- t_{n-1} sem over the seeds of each (scene, H_d, theta) group
(:mod:`analysis.science.ensemble`); the volume trends are least-squares lines of ln y on
ln A over every run of one angle, their slopes with Student-t intervals on n - 2 degrees of
freedom (the trend fits: :mod:`analysis.science.slide_trends`); a slope whose interval holds 0 is
"not resolved".

The paper's statements tested (``paper_rows``):

* Eq. 22 in 2-D (theory.spread_length_2d, shape "symmetric"): R_f = (A / tan alpha)^(1/2), with
  the deposit's own area A_f and foot angle alpha_fit; so R_f grows as A^(1/2) at a fixed foot angle;
* the foot angle independent of the volume for large slides (Campbell et al. 1995, 1.5 deg);
* Eq. 23: L = R_i + L_COM + R_f (an identity of the measured lengths, docs/slide.md), with the
  paper's estimate R_i = (H - H_COM) / tan(theta) (H_COM the released COM height);
* Eq. 24 in 2-D (theory.runout_2d): R_i + L_COM ~ H / mu0 and L = H / mu0 + R_f(A), with the
  project's calibrated mu0 (docs/default_run/rheology.json; also the paper's 0.55) and the
  deposit's foot angle;
* strata order preserved (Campbell et al. 1995);
* the foot angle set by the energy per unit mass rather than the geometry (the paper's conjecture):
  the slope of alpha on ln(energy per unit mass at the foot of the slope) over the runs whose COM
  leaves the slope, and on ln(the largest kinetic energy per unit mass) over every run; the same
  with alpha_bed, the foot angle relative to the bed wherever the distal part lies (valley or
  slope, :func:`analysis.post.deposit.bed_foot_angle`, computed here from the deposit's stored
  profile: alpha_bed = alpha_fit where the valley fit applies).

The slides of one (H_d, theta, thickness_ratio) and seed run at two time steps are paired by seed
(fine minus coarse, Student-t over the pairs: :mod:`analysis.science.slide_fidelity`).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import h5py

import theory
from analysis.post.deposit import bed_foot_angle
from analysis.post.h5io import atomic_path
from analysis.science import slide_fidelity, slide_figures
from analysis.science.ensemble import T_INTERVAL_NOTE, mean_sem
from analysis.science.slide_trends import (angle_trends, linear_fit, main_ratio, resolved, thickness_trends,
                                           volume_trends)
from analysis.science.tables import plus_minus, write_table

PAPER_MU0 = 0.55  # the paper's mu0 (sand), beside the project's calibrated one
QUANTITIES = ("A_i_d2", "A_f_d2", "L_d", "heim_ratio", "R_i_d", "L_com_d", "R_f_d", "H_com_d", "alpha_fit_deg",
              "ke_foot_gd", "ke_foot_gH", "ke_max_gd", "RiLcom_over_H_mu0_paper", "R_f_over_eq22", "R_i_over_paper", "RiLcom_over_H_mu0", "L_over_eq24",
              "strata_rho", "order_rho", "slope_fraction", "detached_fraction", "stop_time", "loop_s", "cpu_s", "n_grains",
              "atoms", "alpha_bed_deg")
CASE_COLUMNS = ("scene", "case", "H_d", "theta", "seed", "n_grains", "atoms", "A_i_d2", "A_f_d2", "L_d", "heim_ratio",
                "R_i_d", "L_com_d", "R_f_d", "H_com_d", "alpha_fit_deg", "alpha_fit_bins", "ke_foot_gd", "ke_max_gd", "t_foot",
                "R_f_over_eq22", "R_i_over_paper", "RiLcom_over_H_mu0", "L_over_eq24", "strata_rho", "order_rho",
                "slope_fraction", "detached_fraction", "fill_time", "stop_time", "simulated_predicted_s", "steps",
                "loop_s", "cpu_s", "cpu_predicted_s", "max_overlap_d_measured", "alpha_bed_deg", "alpha_bed_bins",
                "alpha_bed_where", "alpha_bed_reason", "fidelity", "thickness_ratio", "dt", "toe_d")


def read_case(path, mu0: float) -> dict:
    """One deposit.h5 as a flat row: parameters, metrics, arrays and the derived ratios (lengths in d)."""
    with h5py.File(path, "r") as f:
        row = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        row = {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
        for name in ("time", "x_com", "front", "x", "surface", "h", "grain_x", "grain_y", "grain_radius",
                     "grain_n_release", "grain_in_deposit"):
            row[f"arr_{name}"] = f[name][:]
    d, g = float(row["d"]), float(row["g"])
    for k in ("L", "R_i", "L_com", "R_f", "H_com", "toe", "x_foot", "H"):
        row[f"{k}_d"] = float(row[k]) / d
    row["A_i_d2"], row["A_f_d2"] = float(row["A_i"]) / d**2, float(row["A_f"]) / d**2
    row["ke_foot_gd"] = float(row["ke_foot"]) / (g * d)
    row["ke_max_gd"] = float(row["ke_max"]) / (g * d)
    row["ke_foot_gH"] = float(row["ke_foot"]) / (g * float(row["H"]))
    bed = bed_foot_angle(row["arr_x"], row["arr_surface"], row["arr_surface"] - row["arr_h"], float(row["x_foot"]),
                         float(row["h_min_d"]) * d)
    row["alpha_bed_deg"], row["alpha_bed_bins"] = bed["alpha_bed_deg"], bed["bins"]
    row["alpha_bed_where"], row["alpha_bed_reason"] = bed["where"] or "none", bed["reason"]
    alpha = float(row["alpha_fit_deg"])
    ok = math.isfinite(alpha) and alpha > 0
    r_eq22 = float(theory.spread_length_2d(row["A_f"], alpha, "symmetric")) if ok else math.nan
    row["R_f_eq22_d"] = r_eq22 / d
    row["R_f_over_eq22"] = float(row["R_f"]) / r_eq22 if ok else math.nan
    H_com_i = float(row["y_com_i"])  # released COM height above the valley floor
    row["R_i_over_paper"] = float(row["R_i"]) / ((float(row["H"]) - H_com_i) / math.tan(math.radians(row["theta"])))
    row["RiLcom_over_H_mu0"] = (float(row["R_i"]) + float(row["L_com"])) / (float(row["H"]) / mu0)
    row["RiLcom_over_H_mu0_paper"] = (float(row["R_i"]) + float(row["L_com"])) / (float(row["H"]) / PAPER_MU0)
    L24 = float(theory.runout_2d(row["H"], row["A_f"], mu0=mu0, alpha_thr=alpha).L) if ok else math.nan
    row["L_over_eq24"] = float(row["L"]) / L24 if ok else math.nan
    row["path"] = str(path)
    return row


def ensembles(rows: list[dict]) -> list[dict]:
    """One row per (scene, H_d, theta): n seeds, mean, sem and t-interval of :data:`QUANTITIES`."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["scene"], float(r["H_d"]), float(r["theta"])), []).append(r)
    out = []
    for (scene, H_d, theta), rs in sorted(groups.items(), key=lambda kv: (kv[0][2], kv[0][1], kv[0][0])):
        row = {"scene": scene, "H_d": H_d, "theta": theta, "n_seeds": len(rs),
               "thickness_ratio": float(rs[0]["thickness_ratio"])}
        for q in QUANTITIES:
            s = mean_sem([r[q] for r in rs])
            row[f"{q}_mean"], row[f"{q}_sem"], row[f"{q}_ci"] = s["mean"], s["sem"], s["ci"]
        row["alpha_bed_where"] = "/".join(sorted({r["alpha_bed_where"] for r in rs}))
        out.append(row)
    return out


def _pm_row(claim: str, paper: str, stat: dict, verdict: str) -> dict:
    return {"paper says": claim, "paper's value": paper, "measured": plus_minus(stat["mean"], stat["ci"]),
            "n": stat["n"], "verdict": verdict}


def _within(stat: dict, target: float) -> str:
    if stat["n"] < 2 or not math.isfinite(stat["ci"]):
        return "not resolved (one run)"
    return ("consistent" if abs(stat["mean"] - target) <= stat["ci"] else
            ("measured above" if stat["mean"] > target else "measured below"))


def paper_rows(rows: list[dict], trends: list[dict], mu0: float) -> list[dict]:
    """The "paper says -> measured" rows for Eqs. 22-24 and the deposit's shape (module docstring)."""
    out = []
    s = mean_sem([r["R_f_over_eq22"] for r in rows])
    out.append(_pm_row("Eq. 22 (2-D, symmetric triangle): R_f = (A_f / tan α)^½, α the distal foot angle",
                       "R_f / (A_f/tan α)^½ = 1", s, _within(s, 1.0)))
    for t in trends:
        e = {"mean": t["R_f_d_exp"], "ci": t["R_f_d_exp_ci"], "n": t["n_runs"]}
        out.append(_pm_row(f"Eq. 22 at a fixed foot angle: R_f ∝ A^½ (θ = {t['theta']:g}°, A = "
                           f"{t['A_min_d2']:.0f}–{t['A_max_d2']:.0f} d²)", "exponent 0.5", e, _within(e, 0.5)))
        a = {"mean": t["alpha_fit_deg_exp"], "ci": t["alpha_fit_deg_exp_ci"], "n": t["n_runs"]}
        out.append(_pm_row(f"α independent of the volume for large slides (Campbell et al. 1995), θ = {t['theta']:g}°",
                           "d ln α / d ln A = 0", a, _within(a, 0.0)))
    for t in thickness_trends(rows):
        e = {"mean": t["heim_ratio_exp"], "ci": t["heim_ratio_exp_ci"], "n": t["n_runs"]}
        out.append(_pm_row(f"H/L falls with the volume at a fixed drop H (Figs. 2, 7): H = {t['H_d']:g} d, θ = "
                           f"{t['theta']:g}°, h/H = {t['ratio_min']:g}–{t['ratio_max']:g}, d ln(H/L)/d ln A",
                           "< 0", e, resolved(t["heim_ratio_exp"], t["heim_ratio_exp_ci"])))
    s = mean_sem([r["R_i_over_paper"] for r in rows])
    out.append(_pm_row("Eq. 23: R_i = (H − H_COM)/tan θ", "ratio 1", s, _within(s, 1.0)))
    s = mean_sem([r["RiLcom_over_H_mu0"] for r in rows])
    out.append(_pm_row(f"Eq. 24: R_i + L_COM ≈ H/μ₀ (μ₀ = {mu0:.3g}, the project's calibration)", "ratio 1", s,
                       _within(s, 1.0)))
    s = mean_sem([r["RiLcom_over_H_mu0_paper"] for r in rows])
    out.append(_pm_row(f"Eq. 24: R_i + L_COM ≈ H/μ₀ (the paper's μ₀ = {PAPER_MU0:g})", "ratio 1", s, _within(s, 1.0)))
    s = mean_sem([r["L_over_eq24"] for r in rows])
    out.append(_pm_row("Eq. 24 (2-D): L = H/μ₀ + (A_f/tan α)^½", "ratio 1", s, _within(s, 1.0)))
    s = mean_sem([r["strata_rho"] for r in rows])
    out.append(_pm_row("strata order preserved (Campbell et al. 1995)", "rank correlation ρ = 1", s, _within(s, 1.0)))
    fit = linear_fit([math.log(r["ke_foot_gd"]) if r["ke_foot_gd"] > 0 else math.nan for r in rows],
                     [r["alpha_fit_deg"] for r in rows])
    e = {"mean": fit["slope"], "ci": fit["slope_ci"], "n": fit["n"]}
    out.append(_pm_row("α set by the energy per unit mass (the paper's conjecture): dα/d ln ε_foot [°], every run "
                       "whose COM leaves the slope", "≠ 0 (a trend)", e, resolved(fit["slope"], fit["slope_ci"])))
    fit = linear_fit([math.log(r["ke_max_gd"]) for r in rows], [r["alpha_fit_deg"] for r in rows])
    e = {"mean": fit["slope"], "ci": fit["slope_ci"], "n": fit["n"]}
    out.append(_pm_row("the same against the largest kinetic energy per unit mass ε_max: dα/d ln ε_max [°], every run",
                       "≠ 0 (a trend)", e, resolved(fit["slope"], fit["slope_ci"])))
    for t in angle_trends(rows):
        e = {"mean": t["alpha_vs_ln_ke_max"], "ci": t["alpha_vs_ln_ke_max_ci"], "n": t["n_runs"]}
        out.append(_pm_row(f"the same at a fixed H = {t['H_d']:g} d across θ = {t['theta_min']:g}–{t['theta_max']:g}° "
                           f"(A falls from {t['A_max_d2']:.0f} to {t['A_min_d2']:.0f} d² as ε rises)",
                           "< 0 if set by the energy, > 0 if by the volume", e,
                           resolved(t["alpha_vs_ln_ke_max"], t["alpha_vs_ln_ke_max_ci"])))
    out.extend(bed_angle_rows(rows))
    return out


def bed_angle_rows(rows: list[dict]) -> list[dict]:
    """The energy rows again with alpha_bed (the foot angle relative to the bed, valley or slope)."""
    where = ", ".join(f"{w} {n}" for w, n in sorted(where_counts(rows).items()))
    out = []
    fit = linear_fit([math.log(r["ke_foot_gd"]) if r["ke_foot_gd"] > 0 else math.nan for r in rows],
                     [r["alpha_bed_deg"] for r in rows])
    e = {"mean": fit["slope"], "ci": fit["slope_ci"], "n": fit["n"]}
    out.append(_pm_row(f"α_bed (foot angle to the bed, distal fit on the valley or the slope; runs by where: {where}) "
                       "set by the energy per unit mass: dα_bed/d ln ε_foot [°], every run whose COM leaves the slope",
                       "≠ 0 (a trend)", e, resolved(fit["slope"], fit["slope_ci"])))
    fit = linear_fit([math.log(r["ke_max_gd"]) for r in rows], [r["alpha_bed_deg"] for r in rows])
    e = {"mean": fit["slope"], "ci": fit["slope_ci"], "n": fit["n"]}
    out.append(_pm_row("α_bed against ε_max: dα_bed/d ln ε_max [°], every run", "≠ 0 (a trend)", e,
                       resolved(fit["slope"], fit["slope_ci"])))
    for t in angle_trends(rows):
        e = {"mean": t["alpha_bed_vs_ln_ke_max"], "ci": t["alpha_bed_vs_ln_ke_max_ci"], "n": t["alpha_bed_n"]}
        out.append(_pm_row(f"α_bed at a fixed H = {t['H_d']:g} d across θ = {t['theta_min']:g}–{t['theta_max']:g}°: "
                           "dα_bed/d ln ε_max [°]", "< 0 if set by the energy, > 0 if by the volume", e,
                           resolved(t["alpha_bed_vs_ln_ke_max"], t["alpha_bed_vs_ln_ke_max_ci"])))
    return out


def bed_angle_note(rows: list[dict], ens: list[dict]) -> str:
    """The summary's line on alpha_bed: where its fits lay and the groups where it differs from alpha."""
    where = ", ".join(f"{w} {n}" for w, n in sorted(where_counts(rows).items()))
    same = sum(1 for r in rows if float(r["alpha_bed_deg"]) == float(r["alpha_fit_deg"]))
    differ = [f"θ = {e['theta']:g}°, H = {e['H_d']:g} d: {plus_minus(e['alpha_bed_deg_mean'], e['alpha_bed_deg_ci'])}°"
              for e in ens if not e["alpha_bed_deg_mean"] == e["alpha_fit_deg_mean"]]
    return (f"- α_bed, the foot angle to the bed wherever the distal part lies (the valley fit α where it applies, "
            f"else the whole profile): fits on {where} (runs); α_bed = α in {same} of {len(rows)} runs"
            + (f"; groups where it differs: {'; '.join(differ)}." if differ else "."))


def where_counts(rows: list[dict]) -> dict[str, int]:
    """Runs by where their alpha_bed fit lay: valley, slope, both or none (NaN)."""
    out: dict[str, int] = {}
    for r in rows:
        out[r["alpha_bed_where"]] = out.get(r["alpha_bed_where"], 0) + 1
    return out


def cost_by_height(rows: list[dict], full_sweep_json=None) -> dict:
    """Measured / predicted CPU per slope height H_d (mean +- t interval over its runs) and, given the
    predicted full sweep (``analysis.dem.slide_cost --json``), its prediction scaled by the measured
    ratio of each height (heights not run: the ratio of the nearest height run)."""
    by: dict[float, list[float]] = {}
    for r in rows:
        by.setdefault(float(r["H_d"]), []).append(float(r["cpu_s"]) / float(r["cpu_predicted_s"]))
    ratios = {f"{H:g}": mean_sem(v) for H, v in sorted(by.items())}
    out = {"cpu_over_predicted_by_H": ratios}
    if full_sweep_json is not None:
        sweep = json.loads(Path(full_sweep_json).read_text())
        heights = sorted(by)
        scaled = 0.0
        for case in sweep["rows"]:
            H = float(case["case"].split("_")[0][1:])
            near = min(heights, key=lambda h: abs(math.log(h / H)))
            scaled += case["cpu_s"] * ratios[f"{near:g}"]["mean"]
        out["full_sweep_cpu_min_predicted"] = sweep["cpu_min_total"]
        out["full_sweep_cpu_min_scaled"] = scaled / 60.0
    return out


def summarize_slides(deposits, rheology_json, outputs, full_sweep_json=None) -> dict:
    """deposit.h5 files (every slide scene) and the calibrated rheology -> the ensemble table (CSV +
    Markdown), the case table, the paper rows (CSV + Markdown), the headline numbers (JSON) and the
    figures, and the fidelity table of the slides run at two time steps (``outputs``: summary, md, cases,
    paper_rows, paper_rows_csv, fits, figure, pictures, series, fidelity_csv, fidelity_md paths;
    :mod:`analysis.science.slide_fidelity`)."""
    mu0 = float(json.loads(Path(rheology_json).read_text())["mu0"])
    rows = [read_case(p, mu0) for p in deposits]
    if not rows:
        raise ValueError("slide_summary: no deposits (the config has no slide cases)")
    ens = ensembles(rows)
    trends = volume_trends(rows)
    write_table([{k: r.get(k) for k in CASE_COLUMNS} for r in rows], csv_path=outputs.cases)
    md_rows = [{"θ [°]": e["theta"], "H [d]": e["H_d"] if e["thickness_ratio"] == main_ratio(rows) else
                f"{e['H_d']:g} (h/H {e['thickness_ratio']:g})", "seeds": e["n_seeds"], "A [d²]": f"{e['A_i_d2_mean']:.0f}",
                "L_COM [d]": plus_minus(e["L_com_d_mean"], e["L_com_d_ci"]),
                "R_f [d]": plus_minus(e["R_f_d_mean"], e["R_f_d_ci"]),
                "H/L": plus_minus(e["heim_ratio_mean"], e["heim_ratio_ci"]),
                "α [°]": plus_minus(e["alpha_fit_deg_mean"], e["alpha_fit_deg_ci"]),
                "ε_foot [g d]": plus_minus(e["ke_foot_gd_mean"], e["ke_foot_gd_ci"]),
                "strata ρ": plus_minus(e["strata_rho_mean"], e["strata_rho_ci"])} for e in ens]
    notes = ["# Finite slides: the runout decomposition against the volume", "",
             "DEM: a layer covering a glued slope from its top at height H down to the valley, released and run "
             "until at rest (docs/slide.md). Lengths in grain diameters d, ε_foot the kinetic energy per unit "
             "mass when the COM crosses the foot of the slope, in g d. Mean ± 95 % Student-t interval over "
             "seeds. " + T_INTERVAL_NOTE, ""]
    for t in trends:
        notes.append(f"- θ = {t['theta']:g}°, {t['n_runs']} runs, A = {t['A_min_d2']:.0f}–{t['A_max_d2']:.0f} d²: "
                     f"d ln/d ln A of L_COM/H {plus_minus(t['L_com_d_over_H_exp'], t['L_com_d_over_H_exp_ci'])} "
                     f"({resolved(t['L_com_d_over_H_exp'], t['L_com_d_over_H_exp_ci'])}), R_f/H "
                     f"{plus_minus(t['R_f_d_over_H_exp'], t['R_f_d_over_H_exp_ci'])} "
                     f"({resolved(t['R_f_d_over_H_exp'], t['R_f_d_over_H_exp_ci'])}), L/H "
                     f"{plus_minus(t['L_d_over_H_exp'], t['L_d_over_H_exp_ci'])} "
                     f"({resolved(t['L_d_over_H_exp'], t['L_d_over_H_exp_ci'])}); of α "
                     f"{plus_minus(t['alpha_fit_deg_exp'], t['alpha_fit_deg_exp_ci'])} "
                     f"({resolved(t['alpha_fit_deg_exp'], t['alpha_fit_deg_exp_ci'])}). At the fixed geometry "
                     f"every length ∝ H without a volume effect: a resolved slope is a volume effect.")
    for t in thickness_trends(rows):
        notes.append(f"- Fixed drop H = {t['H_d']:g} d at θ = {t['theta']:g}°, h/H = {t['ratio_min']:g}–"
                     f"{t['ratio_max']:g} ({t['n_runs']} runs, A = {t['A_min_d2']:.0f}–{t['A_max_d2']:.0f} d²): "
                     f"d ln/d ln A of H/L {plus_minus(t['heim_ratio_exp'], t['heim_ratio_exp_ci'])}, of L_COM "
                     f"{plus_minus(t['L_com_d_exp'], t['L_com_d_exp_ci'])}, of R_f "
                     f"{plus_minus(t['R_f_d_exp'], t['R_f_d_exp_ci'])}; dα/d ln A "
                     f"{plus_minus(t['alpha_vs_ln_A'], t['alpha_vs_ln_A_ci'])}°.")
    notes.append(bed_angle_note(rows, ens))
    pair_sets = slide_fidelity.write(rows, outputs.fidelity_csv, outputs.fidelity_md)
    notes.extend(slide_fidelity.summary_lines(pair_sets))
    write_table(ens, csv_path=outputs.summary, md_path=outputs.md, notes=notes, md_rows=md_rows)
    prow = paper_rows(rows, trends, mu0)
    write_table(prow, csv_path=outputs.paper_rows_csv, md_path=outputs.paper_rows,
                notes=["# Finite slides: paper says → measured (Eqs. 22–24)", "",
                       "Ratios: mean ± 95 % Student-t interval over every run; exponents and slopes: least-squares "
                       "fits over every run with their 95 % t intervals (n − 2 dof). 'consistent' = the paper's "
                       "value inside the interval; 'not resolved' = the interval holds 0.", ""])
    fits = {"mu0": mu0, "cases": len(rows), "groups": len(ens), "trends": trends, "fidelity": pair_sets,
            "trends_by_theta": {f"{t['theta']:g}": t for t in trends},
            "angle_trends_by_H": {f"{t['H_d']:g}": t for t in angle_trends(rows)},
            "thickness_ratio_main": main_ratio(rows),
            "thickness_trends": {f"{t['theta']:g}_{t['H_d']:g}": t for t in thickness_trends(rows)},
            "grains_max": max(int(r["n_grains"]) for r in rows), "atoms_max": max(int(r["atoms"]) for r in rows),
            "loop_s_total": sum(float(r["loop_s"]) for r in rows), "cpu_s_total": sum(float(r["cpu_s"]) for r in rows),
            "cpu_s_max": max(float(r["cpu_s"]) for r in rows),
            "cpu_over_predicted": mean_sem([float(r["cpu_s"]) / float(r["cpu_predicted_s"]) for r in rows]),
            "A_min_d2": min(r["A_i_d2"] for r in rows), "A_max_d2": max(r["A_i_d2"] for r in rows),
            "strata_rho": mean_sem([r["strata_rho"] for r in rows]),
            "slope_fraction": mean_sem([r["slope_fraction"] for r in rows]),
            "alpha_vs_ln_ke_foot": linear_fit([math.log(r["ke_foot_gd"]) if r["ke_foot_gd"] > 0 else math.nan
                                               for r in rows], [r["alpha_fit_deg"] for r in rows]),
            "alpha_vs_ln_ke_max": linear_fit([math.log(r["ke_max_gd"]) for r in rows],
                                             [r["alpha_fit_deg"] for r in rows]),
            "slide_tau_max": max(float(r["stop_time"]) / math.sqrt(float(r["H"]) / float(r["g"])) for r in rows),
            "runs_com_past_foot": sum(1 for r in rows if math.isfinite(r["ke_foot_gd"])),
            "alpha": mean_sem([r["alpha_fit_deg"] for r in rows]),
            "alpha_fit_nan_runs": sum(1 for r in rows if not math.isfinite(float(r["alpha_fit_deg"]))),
            "alpha_bed": mean_sem([r["alpha_bed_deg"] for r in rows]),
            "alpha_bed_where": where_counts(rows),
            "alpha_bed_differs_runs": sum(1 for r in rows if not float(r["alpha_bed_deg"]) == float(r["alpha_fit_deg"])),
            "alpha_bed_vs_ln_ke_foot": linear_fit([math.log(r["ke_foot_gd"]) if r["ke_foot_gd"] > 0 else math.nan
                                                   for r in rows], [r["alpha_bed_deg"] for r in rows]),
            "alpha_bed_vs_ln_ke_max": linear_fit([math.log(r["ke_max_gd"]) for r in rows],
                                                 [r["alpha_bed_deg"] for r in rows]),
            "RiLcom_over_H_mu0": mean_sem([r["RiLcom_over_H_mu0"] for r in rows]),
            "RiLcom_over_H_mu0_paper": mean_sem([r["RiLcom_over_H_mu0_paper"] for r in rows]),
            "R_f_over_eq22": mean_sem([r["R_f_over_eq22"] for r in rows]),
            "L_over_eq24": mean_sem([r["L_over_eq24"] for r in rows])}
    fits.update(cost_by_height(rows, full_sweep_json))
    with atomic_path(outputs.fits) as tmp:
        Path(tmp).write_text(json.dumps(fits, indent=1, sort_keys=True, default=float) + "\n")
    slide_figures.figure(rows, ens, outputs.figure, main_ratio(rows))
    slide_figures.deposit_pictures(rows, outputs.pictures)
    slide_figures.series_figure(rows, outputs.series)
    return fits
