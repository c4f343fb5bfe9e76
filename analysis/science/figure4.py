"""Figure 4 of Parez & Aharonov (2015): velocity profiles on the flat plane until the layer stops, DEM
ensemble against Eq. 16 and the solver from the DEM's exit profile, the DEM − Eq. 16 gap, and the
creeping layer's table (conventions: ``analysis.science.figures``)."""
from __future__ import annotations

import math
import warnings

import matplotlib.pyplot as plt
import numpy as np

import theory
from analysis.science import compare, compare_flat, compare_runout, ensemble, verdicts
from analysis.science.models import as_model, flowing_thickness
from analysis.science.tables import plus_minus, write_table
from analysis.science.figure_style import (_band, _footer, _model_pair, group_attrs, provenance)


# ----------------------------------------------------------------------------- Figure 4
FIG4_NOTES = [
    "Figure 4 ensemble: depth-averaged and surface velocity on the flat plane at each time after the switch until "
    "the layer stops, seeds pooled: *_mean ± *_sem over seeds (NaN for one seed: not resolved), *_resolved = t sem.",
    ensemble.T_INTERVAL_NOTE,
    "eq16 / solver: Eq. 16 with locking and solve_flat from the seed-mean DEM exit profile (paper's law, on "
    "h_flow); eq16_sd: 1σ band from the calibrated covariance.  gap_eq16 = v̄_DEM − v̄_Eq.16, resolved when it "
    "exceeds gap_eq16_resolution = √((t sem)² + (1.96 σ_Eq.16)²).",
]


def fig4_transient_lines(rows) -> list[str]:
    """Where the DEM − Eq. 16 gap of the depth-averaged velocity opens: the share of the largest gap reached
    within the first 0.25 s after the switch (the switching transient), and where it is resolved."""
    rs = [r for r in rows if math.isfinite(r["gap_eq16"])]
    if len(rs) < 3:
        return []
    big = max(rs, key=lambda r: abs(r["gap_eq16"]))
    early = [r for r in rs if 0 < r["t_rel"] <= 0.25 + 1e-6]
    res = [f"{r['t_rel']:.3g}" for r in rs if r["gap_eq16_resolved"]]
    line = (f"Gap v̄_DEM − v̄_Eq.16: largest {big['gap_eq16']:+.3g} m/s at t − t_s = {big['t_rel']:.3g} s "
            f"(resolution {big['gap_eq16_resolution']:.2g})")
    if early and big["gap_eq16"]:
        line += (f"; {100 * early[-1]['gap_eq16'] / big['gap_eq16']:.0f} % of it is reached by "
                 f"t − t_s = {early[-1]['t_rel']:.3g} s (the switching transient)")
    line += "; resolved at t − t_s = " + (", ".join(res) + " s" if res else "no time") + "."
    return [line]


def rest_times(cases, step=0.5, early=(0.0, 0.25, 0.5)) -> tuple:
    """Figure 4's times after the switch [s]: ``early``, then every ``step`` until the first seed stops
    (its stop state, ``compare_runout.measured_runout``: t_flat)."""
    t_stop = min(compare_runout.measured_runout(com, a)["t_flat"] for com, _, a in cases)
    later = np.arange(early[-1] + step, t_stop, step)
    return tuple(float(t) for t in early if t < t_stop) + tuple(float(t) for t in later)


def figure4(cases, rh=None, times_rel=(0.0, 0.25, 0.5, 0.75, 1.0, 1.25), attrs=None, **kw):
    """vx(y) on the flat plane at several times: DEM ensemble (mean, sem band), Eq. 16 dashed with
    its band, solve_flat dotted.

    ``cases``: list of (com, prof, attrs) of the seeds of one deceleration case (the old call
    ``figure4(com, prof, attrs, rh)`` still works).  Both theories start from the seed-mean DEM
    profile at the snapshot nearest the stage switch, on a depth axis mapped onto the model's
    h_flow (``compare_flat.exit_profile``), so the figure tests the deceleration.
    Returns (fig, table rows).
    """
    if isinstance(cases, dict):  # old signature figure4(com, prof, attrs, rh)
        com, prof, attrs_, rh_ = cases, rh, times_rel, attrs
        cases, rh = [(com, prof, attrs_)], rh_
        times_rel = kw.pop("times", (0.0, 0.25, 0.5, 0.75, 1.0, 1.25))
    paper = as_model(rh)
    r = paper.rheology()
    fps = [compare_flat.flat_profiles(com, prof, a, r, times_rel, solver=False) for com, prof, a in cases]
    a0 = group_attrs([a for _, _, a in cases])
    hf = compare.theory_thickness(a0, r)
    d, g = float(a0["d"]), float(a0.get("g", 9.81))
    xi = np.linspace(0.0, 1.0, 200)
    v_s = np.mean([np.interp(xi, fp["y_th"] / fp["h_flow"], fp["v_s"]) for fp in fps], axis=0)
    t_rel = np.mean([fp["t_rel"] for fp in fps], axis=0)
    y_th = xi * hf
    # DEM: every seed on the first seed's depth grid
    y_dem = fps[0]["y_dem"]
    order = np.argsort(y_dem)
    fig, ax = plt.subplots(figsize=(5.8, 5.4))
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, len(t_rel)))
    grid = theory.solver.make_grid(hf, 200).y
    v0 = np.maximum(np.interp(grid, y_th, v_s), 0.0)
    v0[-1] = 0.0
    fs = theory.solve_flat(v0, hf, d, r, g, n_nodes=200, t_eval=np.maximum(t_rel, 0.0))
    rows = []
    for k, tr in enumerate(t_rel):
        c = colors[k]
        V = []
        for fp in fps:
            yy, vv = fp["y_dem"], fp["v_dem"][k]
            o = np.argsort(yy)
            vi = np.interp(y_dem[order], yy[o], np.where(np.isfinite(vv[o]), vv[o], np.nan), left=np.nan, right=np.nan)
            V.append(vi)
        V = np.array(V)
        n = V.shape[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(V, axis=0)
            sem = np.nanstd(V, axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(mean.shape, np.nan)
        yd = y_dem[order]
        ax.plot(mean, yd, "-", color=c, lw=1.4, label=f"t - t_s = {tr:.2f} s")
        if n > 1:
            ax.fill_betweenx(yd, mean - sem, mean + sem, color=c, alpha=0.3, lw=0)
        b16 = paper.band(lambda rr, k=k: compare_flat.eq16_profiles(v_s, y_th, [t_rel[k]],
                                                                flowing_thickness(a0, rr.nu), d, rr, g)[0])
        _band(ax, y_th, b16, c, "--", horizontal=True, lw=1.1)
        ax.plot(fs.v[:, k], fs.y, ":", color=c, lw=1.5)
        ok = np.isfinite(V) & (yd >= 0) & (yd <= hf)
        dav = [float(np.mean(V[i][ok[i]])) if ok[i].any() else float("nan") for i in range(n)]
        top = [float(V[i][ok[i]][0]) if ok[i].any() else float("nan") for i in range(n)]
        s1, s2 = ensemble.mean_sem(dav), ensemble.mean_sem(top)
        v16, sd16 = float(np.mean(b16.central)), float(np.mean(b16.sd))
        v_sol = float(np.trapezoid(fs.v[:, k], fs.y) / hf)
        gap_res = verdicts.combined_halfwidth(s1["ci"], sd16) if math.isfinite(s1["ci"]) else float("nan")
        rows.append({"t_rel": float(tr), "n_seeds": n, "v_depth_mean_dem_mean": s1["mean"],
                     "v_depth_mean_dem_sem": s1["sem"],
                     "v_depth_mean_dem_resolved": s1["ci"],
                     "v_surface_dem_mean": s2["mean"], "v_surface_dem_sem": s2["sem"],
                     "v_depth_mean_eq16": v16, "v_depth_mean_eq16_sd": sd16, "v_depth_mean_solver": v_sol,
                     "gap_eq16": s1["mean"] - v16, "gap_eq16_resolution": gap_res,
                     "gap_eq16_resolved": (abs(s1["mean"] - v16) > gap_res) if math.isfinite(gap_res) else None,
                     "gap_solver": s1["mean"] - v_sol,
                     "note": "" if n > 1 else "one seed: sem not resolved"})
    h = hf
    ax.set_ylim(h * 1.02, -0.05 * h)
    ax.set_xlim(left=-0.1)
    ax.set_xlabel(r"$v_x$ [m/s]")
    ax.set_ylabel("depth below the flowing surface y [m] (base at h_flow)")
    ax.plot([], [], "k-", label=f"DEM (mean of {len(cases)} seed{'s' if len(cases) > 1 else ''})")
    ax.plot([], [], "k--", label="Eq. 16 (+ locking), 1σ band")
    ax.plot([], [], "k:", label="solve_flat (locking)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"Figure 4: deceleration on the flat plane, h = {float(a0['h_d']):g} d, "
                 f"θ = {float(a0['theta']):g}°", fontsize=10)
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.2)
    src = fps[0]["switch_source"]
    _footer(fig, provenance([a for _, _, a in cases]) + f"; t_s = DEM snapshot at {fps[0]['exit_time']:.2f} s "
            f"(switch at {fps[0]['t_switch']:.2f} s, from the {src})", [paper])
    return fig, rows


def make_figure4(com_paths, profile_paths, rheology_path, figure_path, csv_path=None, md_path=None,
                 creep_csv=None, creep_md=None):
    from analysis.post.h5io import read

    if isinstance(com_paths, (str, bytes)) or hasattr(com_paths, "__fspath__"):
        com_paths, profile_paths = [com_paths], [profile_paths]
    paper, _ = _model_pair(rheology_path)
    cases = []
    for c, p in zip(com_paths, profile_paths):
        com, _ = read(c)
        prof, attrs = read(p)
        cases.append((com, prof, attrs))
    fig, rows = figure4(cases, paper, times_rel=rest_times(cases))
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    if csv_path is not None or md_path is not None:
        write_table(rows, csv_path, md_path, notes=FIG4_NOTES + fig4_transient_lines(rows),
                    md_rows=fig4_md_rows(rows))
    if creep_csv is not None or creep_md is not None:
        from analysis.science import creep

        table = creep.creep_table(cases, paper.params["mu0"])
        write_table(table, creep_csv, creep_md, notes=creep.NOTES, md_rows=creep.md_rows(table))
    return rows


def fig4_md_rows(rows) -> list[dict]:
    """The reader's columns of fig4_ensemble.md: DEM as 'mean ± t half-width', Eq. 16 ± 1σ, the solver."""
    return [{"t − t_s [s]": f"{r['t_rel']:.3g}", "n": r["n_seeds"],
             "v̄ DEM [m/s]": plus_minus(r["v_depth_mean_dem_mean"], r["v_depth_mean_dem_resolved"]),
             "v_surface DEM [m/s]": plus_minus(r["v_surface_dem_mean"],
                                               ensemble.t_halfwidth(r["v_surface_dem_sem"], r["n_seeds"])),
             "v̄ Eq. 16 (1σ)": f"{r['v_depth_mean_eq16']:.3g} ± {r['v_depth_mean_eq16_sd']:.2g}",
             "v̄ solver": f"{r['v_depth_mean_solver']:.3g}",
             "DEM − Eq. 16": plus_minus(r["gap_eq16"], r["gap_eq16_resolution"], "{:+.3g}")
             + ("" if r["gap_eq16_resolved"] is None else " (resolved)" if r["gap_eq16_resolved"] else
                " (not resolved)"), "note": r["note"]} for r in rows]
