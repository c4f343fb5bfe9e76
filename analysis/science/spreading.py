"""Column collapse: ensembles over seeds, the published 2-D scalings, a figure.

Published references (reference numbers, cited with their sources; none is fitted here):

* Lube, Huppert, Sparks & Freundt (2005), Phys. Rev. E 72, 041301, quasi-2-D channel
  experiments: (L_f - L_i)/L_i = 1.2 a for a < 2.3 and 1.9 a^(2/3) above; H_f = H_i
  (H_f/L_i = a) for a < 1.15 and H_f/L_i = a^(2/5) above.
* Kumar (2015), PhD thesis, University of Cambridge, ch. 4 (2-D DEM of disks after the
  Lajeunesse et al. 2004 set-up): (L_f - L_i)/L_i = 1.67 a for a <~ 2.3 and 2.5 a^(2/3) above.
* Lajeunesse et al. (2004), as used by Parez & Aharonov (2015, sec. 2.2.4): the foot angle
  falls from the angle of repose (a -> 0) to a saturated alpha_thr = 5 deg for a > 3.

Statistics: mean +- t_{n-1} sem over the seeds of each (scene, L_i_d, aspect) group
(:mod:`analysis.science.ensemble`); the power law of the tall columns is a least-squares
line of ln[(L_f - L_i)/L_i] on ln a over every seed of the groups with a >= ``A_TALL``,
its exponent with a Student-t interval on n - 2 degrees of freedom.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np

from analysis.post.h5io import atomic_path
from analysis.science import fidelity
from analysis.science.ensemble import T_INTERVAL_NOTE, mean_sem, t_quantile
from analysis.science.tables import plus_minus, write_table

A_TALL = 3.0  # the a^(2/3) regime of the published fits starts at a ~ 2.3-3
FOOT_ANGLE_SATURATION_DEG = 5.0  # Lajeunesse et al. 2004, via Parez & Aharonov 2015
QUANTITIES = ("aspect_measured", "runout_norm", "height_norm", "alpha_fit_deg", "alpha_area_deg",
              "alpha_mean_deg", "R_f_norm", "L_com_norm", "energy_gd", "strata_rho", "detached_fraction", "stop_time", "loop_s",
              "n_grains")


def lube_runout(a):
    """(L_f - L_i)/L_i of Lube et al. (2005): 1.2 a (a < 2.3), 1.9 a^(2/3) (a >= 2.3)."""
    a = np.asarray(a, float)
    return np.where(a < 2.3, 1.2 * a, 1.9 * a ** (2.0 / 3.0))


def lube_height(a):
    """H_f/L_i of Lube et al. (2005): a (a < 1.15), a^(2/5) (a >= 1.15)."""
    a = np.asarray(a, float)
    return np.where(a < 1.15, a, a ** 0.4)


def kumar_runout(a):
    """(L_f - L_i)/L_i of Kumar (2015, 2-D DEM): 1.67 a (a < 2.3), 2.5 a^(2/3) (a >= 2.3)."""
    a = np.asarray(a, float)
    return np.where(a < 2.3, 1.67 * a, 2.5 * a ** (2.0 / 3.0))


def read_case(path) -> dict:
    """One deposit.h5 as a flat row: case parameters, deposit metrics and the profile arrays."""
    with h5py.File(path, "r") as f:
        row = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        row = {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
        row["profile_x"], row["profile_h"] = f["x"][:], f["h"][:]
        row["grain_x"], row["grain_y"], row["grain_radius"] = f["grain_x"][:], f["grain_y"][:], f["grain_radius"][:]
        row["grain_y_release"] = f["grain_y_release"][:]
    L_i = float(row["L_i"])
    row["R_f_norm"], row["L_com_norm"] = row["R_f"] / L_i, row["L_com"] / L_i
    # potential energy released per unit mass [J/kg] (COM drop), and in units of g d
    row["energy_per_mass"] = float(row["g"]) * (row["y_com_i"] - row["y_com_f"])
    row["energy_gd"] = row["energy_per_mass"] / (float(row["g"]) * float(row["d"]))
    # strata: rank correlation of the grains' final height with their height in the column
    # (1 = the vertical order of the column kept in the deposit)
    from scipy.stats import spearmanr

    row["strata_rho"] = float(spearmanr(row["grain_y_release"], row["grain_y"]).statistic)
    row["path"] = str(path)
    return row


def ensembles(rows: list[dict]) -> list[dict]:
    """One row per (scene, L_i_d, aspect): n seeds, mean, sem and t-interval of :data:`QUANTITIES`,
    and the ratio of the mean runout and height to Lube et al. (2005) at the measured aspect ratio."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["scene"], float(r["L_i_d"]), float(r["aspect"])), []).append(r)
    out = []
    for (scene, L_i_d, aspect), rs in sorted(groups.items()):
        row = {"scene": scene, "L_i_d": L_i_d, "aspect": aspect, "n_seeds": len(rs), "dt": float(rs[0]["dt"])}
        for q in QUANTITIES:
            s = mean_sem([r[q] for r in rs])
            row[f"{q}_mean"], row[f"{q}_sem"], row[f"{q}_ci"] = s["mean"], s["sem"], s["ci"]
        a = row["aspect_measured_mean"]
        for name, ref, q in (("runout_over_lube", lube_runout, "runout_norm"),
                             ("height_over_lube", lube_height, "height_norm"),
                             ("runout_over_kumar", kumar_runout, "runout_norm")):
            s = mean_sem([r[q] / float(ref(r["aspect_measured"])) for r in rs])
            row[f"{name}_mean"], row[f"{name}_ci"] = s["mean"], s["ci"]
        row["lube_runout"], row["lube_height"] = float(lube_runout(a)), float(lube_height(a))
        out.append(row)
    return out


def power_law(rows: list[dict], a_min: float = A_TALL, key: str = "runout_norm") -> dict:
    """Least-squares ln(key) = ln(prefactor) + exponent ln(a) over the seeds with a >= a_min
    (a = the measured aspect ratio); exponent and prefactor with 95 % Student-t intervals."""
    tall = [r for r in rows if r["aspect_measured"] >= a_min and r[key] > 0]
    pts = [(r["aspect_measured"], r[key]) for r in tall]
    n = len(pts)
    nan = float("nan")
    if n < 3 or len({r["aspect"] for r in tall}) < 2:  # two nominal aspect ratios at least
        return {"n": n, "exponent": nan, "exponent_ci": nan, "prefactor": nan, "prefactor_ci_factor": nan,
                "a_min": a_min}
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    X = np.column_stack([np.ones(n), x])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    cov = np.linalg.inv(X.T @ X) * float(resid @ resid) / (n - 2)
    t = t_quantile(n - 2)
    return {"n": n, "exponent": float(coef[1]), "exponent_ci": float(t * math.sqrt(cov[1, 1])),
            "prefactor": float(math.exp(coef[0])), "prefactor_ci_factor": float(math.exp(t * math.sqrt(cov[0, 0]))),
            "a_min": a_min}


def prefactor_at(rows: list[dict], exponent: float = 2.0 / 3.0, a_min: float = A_TALL) -> dict:
    """Mean +- t-interval over the seeds with a >= a_min of (L_f - L_i)/L_i / a^exponent: the
    prefactor at the published exponent 2/3, comparable with 1.9 (Lube et al. 2005) and 2.5 (Kumar 2015)."""
    return mean_sem([r["runout_norm"] / r["aspect_measured"] ** exponent for r in rows if r["aspect_measured"] >= a_min])


def linear_prefactor(rows: list[dict], a_max: float = 2.3) -> dict:
    """Mean +- t-interval over the seeds with a < a_max of (L_f - L_i)/(L_i a): the low-a prefactor."""
    return mean_sem([r["runout_norm"] / r["aspect_measured"] for r in rows if r["aspect_measured"] < a_max])


def _errorbar(ax, ens, q, **kw):
    a = [e["aspect_measured_mean"] for e in ens]
    ax.errorbar(a, [e[f"{q}_mean"] for e in ens], yerr=[np.nan_to_num(e[f"{q}_ci"]) for e in ens],
                fmt="o", capsize=3, **kw)


def figure(rows: list[dict], ens: list[dict], path) -> None:
    """Four panels: runout, final height and foot angle against a (DEM mean +- 95 % interval beside
    the published fits), and the foot angle against the energy released per unit mass."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    a_line = np.geomspace(0.3, 25, 200)
    ax = axes[0, 0]
    for scene in dict.fromkeys(e["scene"] for e in ens):
        _errorbar(ax, [e for e in ens if e["scene"] == scene], "runout_norm",
                  label=f"DEM, {scene} (L_i = {ens[[e['scene'] for e in ens].index(scene)]['L_i_d']:g} d)")
    ax.plot(a_line, lube_runout(a_line), "k-", label="Lube et al. 2005 (experiments)")
    ax.plot(a_line, kumar_runout(a_line), "k--", label="Kumar 2015 (2-D DEM)")
    ax.set(xscale="log", yscale="log", xlabel="aspect ratio a = H_i/L_i", ylabel="(L_f − L_i)/L_i",
           title="runout")
    ax.legend(fontsize=7)
    ax = axes[0, 1]
    for scene in dict.fromkeys(e["scene"] for e in ens):
        _errorbar(ax, [e for e in ens if e["scene"] == scene], "height_norm", label=f"DEM, {scene}")
    ax.plot(a_line, lube_height(a_line), "k-", label="Lube et al. 2005")
    ax.set(xscale="log", yscale="log", xlabel="a", ylabel="H_f/L_i", title="final height")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    for scene in dict.fromkeys(e["scene"] for e in ens):
        sub = [e for e in ens if e["scene"] == scene]
        _errorbar(ax, sub, "alpha_fit_deg", label=f"foot angle (distal fit), {scene}")
        _errorbar(ax, sub, "alpha_area_deg", label=f"area angle atan(2A/L_f²), {scene}", mfc="none")
    ax.axhline(FOOT_ANGLE_SATURATION_DEG, color="k", ls=":", label="5° saturation (Lajeunesse et al. 2004)")
    ax.set(xscale="log", xlabel="a", ylabel="angle [deg]", title="foot angle")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    for scene in dict.fromkeys(e["scene"] for e in ens):
        sub = [e for e in ens if e["scene"] == scene]
        ax.errorbar([e["energy_gd_mean"] for e in sub], [e["alpha_fit_deg_mean"] for e in sub],
                    yerr=[np.nan_to_num(e["alpha_fit_deg_ci"]) for e in sub], fmt="o", capsize=3,
                    label=f"{scene} (L_i = {sub[0]['L_i_d']:g} d)")
        for e in sub:
            ax.annotate(f"a={e['aspect']:g}", (e["energy_gd_mean"], e["alpha_fit_deg_mean"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.set(xscale="log", xlabel="energy released per unit mass, g Δy_COM / (g d)", ylabel="foot angle [deg]",
           title="foot angle against energy per unit mass")
    ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


def deposit_pictures(rows: list[dict], path, scene: str | None = None) -> None:
    """The deposits of the first seed of each aspect ratio of ``scene`` (default: the first),
    grains coloured by their height in the released column (the strata)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    scene = scene or rows[0]["scene"]
    first: dict = {}
    for r in sorted((r for r in rows if r["scene"] == scene), key=lambda r: (r["aspect"], r["seed"])):
        first.setdefault(r["aspect"], r)
    fig, axes = plt.subplots(len(first), 1, figsize=(11, 1.3 + 1.2 * len(first)), squeeze=False)
    for ax, (aspect, r) in zip(axes[:, 0], sorted(first.items())):
        x, y, rad = (np.asarray(r[k]) / float(r["L_i"]) for k in ("grain_x", "grain_y", "grain_radius"))
        col = np.asarray(r["grain_y_release"]) / float(r["H_i"])
        ec = EllipseCollection(2 * rad, 2 * rad, 0, units="xy", offsets=np.column_stack([x, y]),
                               offset_transform=ax.transData, array=col, cmap="viridis", clim=(0, 1))
        ax.add_collection(ec)
        ax.set_xlim(-0.2, max(x.max(), 1) + 0.5)
        ax.set_ylim(0, max(y.max(), 0.5) * 1.1)
        ax.set_aspect("equal")
        ax.set_ylabel("y / L_i")
        ax.set_title(f"a = {aspect:g}: (L_f − L_i)/L_i = {r['runout_norm']:.3g}, strata ρ = {r['strata_rho']:.2f}",
                     fontsize=9, loc="left")
    axes[-1, 0].set_xlabel("x / L_i (from the back wall)")
    fig.colorbar(ec, ax=axes[:, 0].tolist(), label="height in the column / H_i", shrink=0.8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)


CASE_COLUMNS = ("scene", "case", "L_i_d", "aspect", "seed", "aspect_measured", "n_grains", "runout_norm",
                "height_norm", "alpha_fit_deg", "alpha_fit_bins", "alpha_area_deg", "alpha_mean_deg", "L_f", "H_f",
                "R_f", "L_com", "R_i", "A_i", "A_f", "energy_per_mass", "energy_gd", "strata_rho", "detached_fraction", "fill_time", "stop_time", "steps",
                "loop_s", "max_overlap_d_measured")


def size_comparison(ens: list[dict]) -> list[dict]:
    """Groups of the same nominal aspect ratio at two column widths: the difference of their mean
    runout, height and foot angle with its Welch 95 % interval (resolved when the interval excludes 0).
    The energy released per unit mass scales with L_i at fixed a, so a foot angle set by the
    energy per unit mass (the paper's conjecture) would differ between them; one set by a would not."""
    from analysis.science.ensemble import welch_interval

    out = []
    for a, dt in sorted({(e["aspect"], e["dt"]) for e in ens}):  # same time step: a size, not a fidelity, change
        same = sorted((e for e in ens if e["aspect"] == a and e["dt"] == dt), key=lambda e: e["L_i_d"])
        for small, big in zip(same, same[1:]):
            if small["L_i_d"] == big["L_i_d"]:
                continue
            row = {"aspect": a, "L_i_d_small": small["L_i_d"], "L_i_d_large": big["L_i_d"],
                   "energy_gd_small": small["energy_gd_mean"], "energy_gd_large": big["energy_gd_mean"]}
            for q in ("runout_norm", "height_norm", "alpha_fit_deg"):
                row[f"{q}_diff"] = big[f"{q}_mean"] - small[f"{q}_mean"]
                row[f"{q}_diff_ci"] = welch_interval(small[f"{q}_sem"], small["n_seeds"], big[f"{q}_sem"],
                                                     big["n_seeds"])
            out.append(row)
    return out


FIDELITY_KEYS = ("L_i_d", "aspect")
FIDELITY_QUANTITIES = {"runout_norm": "(L_f − L_i)/L_i", "height_norm": "H_f/L_i", "alpha_fit_deg": "foot angle [°]",
                       "R_f_norm": "R_f/L_i", "L_com_norm": "L_COM/L_i", "stop_time": "stop time [s]",
                       "max_overlap_d_measured": "largest overlap [d]"}


def fidelity_comparison(rows: list[dict]) -> list[dict]:
    """Cases of the same (L_i_d, aspect, seed) run at two time steps (two scenes): the mean over
    seeds of the paired difference (smaller dt minus larger) of :data:`FIDELITY_QUANTITIES`, with
    its 95 % Student-t interval (:func:`analysis.science.fidelity.paired_comparison`).  Same seed =
    same initial lattice and diameters."""
    return fidelity.paired_comparison(rows, FIDELITY_KEYS, FIDELITY_QUANTITIES)


def summarize_collapses(deposits, summary_csv, summary_md, cases_csv, figure_path, pictures_path=None,
                        fidelity_csv=None, fidelity_md=None) -> dict:
    """deposit.h5 files (every collapse scene) -> the ensemble table (CSV + Markdown with the
    comparison with the literature), the case table, the figure and (given its paths) the
    fidelity table (``analysis.science.fidelity.write_fidelity``); returns the fits."""
    rows = [read_case(p) for p in deposits]
    if not rows:
        raise ValueError("collapse_summary: no deposits (the config has no collapse cases)")
    ens = ensembles(rows)
    write_table([{k: r.get(k) for k in CASE_COLUMNS} for r in rows], csv_path=cases_csv)
    md_rows = [{"scene": e["scene"], "a (measured)": plus_minus(e["aspect_measured_mean"], e["aspect_measured_ci"]),
                "L_i [d]": e["L_i_d"], "seeds": e["n_seeds"], "grains": round(e["n_grains_mean"]),
                "(L_f−L_i)/L_i": plus_minus(e["runout_norm_mean"], e["runout_norm_ci"]),
                "÷ Lube 2005": plus_minus(e["runout_over_lube_mean"], e["runout_over_lube_ci"]),
                "H_f/L_i": plus_minus(e["height_norm_mean"], e["height_norm_ci"]),
                "foot angle [°]": plus_minus(e["alpha_fit_deg_mean"], e["alpha_fit_deg_ci"]),
                "CPU [s]": f"{e['loop_s_mean']:.3g}"} for e in ens]
    notes = [
        "# Column collapse: deposit against the aspect ratio",
        "",
        "DEM: one-sided 2-D columns of the project's grains released on the glued base, run until at rest "
        "(docs/spreading.md). Mean ± 95 % Student-t interval over seeds. " + T_INTERVAL_NOTE,
        "",
    ]
    fits = {}
    for scene in dict.fromkeys(r["scene"] for r in rows):
        sub = [r for r in rows if r["scene"] == scene]
        fit, lin, lam = power_law(sub), linear_prefactor(sub), prefactor_at(sub)
        fits[scene] = {"power_law": fit, "linear_prefactor": lin, "prefactor_at_2_3": lam}
        if math.isfinite(fit["exponent"]):
            notes.append(f"- {scene}, tall columns (a ≥ {A_TALL:g}, {fit['n']} runs): (L_f − L_i)/L_i = "
                         f"{fit['prefactor']:.3g} a^({plus_minus(fit['exponent'], fit['exponent_ci'])}) "
                         f"(prefactor within ×/÷ {fit['prefactor_ci_factor']:.3g}); published: 1.9 a^(2/3) "
                         f"(Lube et al. 2005, experiments), 2.5 a^(2/3) (Kumar 2015, 2-D DEM).")
        if lam["n"] >= 1:
            notes.append(f"- {scene}, tall columns at the published exponent 2/3 ({lam['n']} runs): "
                         f"(L_f − L_i)/(L_i a^(2/3)) = {plus_minus(lam['mean'], lam['ci'])}; published 1.9 "
                         f"(Lube et al. 2005), 2.5 (Kumar 2015).")
        if lin["n"] >= 1:
            notes.append(f"- {scene}, short columns (a < 2.3, {lin['n']} runs): (L_f − L_i)/(L_i a) = "
                         f"{plus_minus(lin['mean'], lin['ci'])}; published: 1.2 (Lube et al. 2005), 1.67 (Kumar 2015).")
    for c in size_comparison(ens):
        notes.append(f"- a = {c['aspect']:g}, L_i = {c['L_i_d_large']:g} d minus {c['L_i_d_small']:g} d (energy "
                     f"released {c['energy_gd_large']:.3g} vs {c['energy_gd_small']:.3g} g d per unit mass): runout "
                     f"{plus_minus(c['runout_norm_diff'], c['runout_norm_diff_ci'])}, H_f/L_i "
                     f"{plus_minus(c['height_norm_diff'], c['height_norm_diff_ci'])}, foot angle "
                     f"{plus_minus(c['alpha_fit_deg_diff'], c['alpha_fit_deg_diff_ci'])}° (Welch 95 %).")
    pair_sets = fidelity_comparison(rows)
    for c in pair_sets:
        notes.append(f"- Fidelity, a = {c['aspect']:g}, L_i = {c['L_i_d']:g} d: {c['fine']} (dt = {c['dt_fine']:.3g} s) "
                     f"minus {c['coarse']} (dt = {c['dt_coarse']:.3g} s), paired by seed ({c['n_pairs']} pairs): runout "
                     f"{plus_minus(c['runout_norm_diff'], c['runout_norm_diff_ci'])}, H_f/L_i "
                     f"{plus_minus(c['height_norm_diff'], c['height_norm_diff_ci'])}, foot angle "
                     f"{plus_minus(c['alpha_fit_deg_diff'], c['alpha_fit_deg_diff_ci'])}°, largest overlap "
                     f"{plus_minus(c['max_overlap_d_measured_diff'], c['max_overlap_d_measured_diff_ci'])} d.")
    notes.append(f"- Foot angle: least-squares line over the distal profile (beyond the last point at half the "
                 f"deposit height, heights ≥ 1.5 d); published saturation {FOOT_ANGLE_SATURATION_DEG:g}° for a > 3 "
                 f"(Lajeunesse et al. 2004, as used by Parez & Aharonov 2015).")
    write_table(ens, csv_path=summary_csv, md_path=summary_md, notes=notes, md_rows=md_rows)
    if fidelity_csv is not None:
        fidelity.write_fidelity(pair_sets, FIDELITY_KEYS, FIDELITY_QUANTITIES,
                                lambda r: f"a = {r['aspect']:g}, L_i = {r['L_i_d']:g} d", fidelity_csv, fidelity_md,
                                "Column collapse: fidelity, the same columns at two time steps")
    figure(rows, ens, figure_path)
    if pictures_path is not None:
        deposit_pictures(rows, pictures_path)
    return {"fits": fits, "groups": len(ens), "cases": len(rows)}


def fits_json(result: dict) -> str:
    """The fits of :func:`summarize_scene` as JSON text (for logs)."""
    return json.dumps(result, sort_keys=True, default=float)
