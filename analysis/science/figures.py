"""Figures 3-5 of Parez & Aharonov (2015) and the mu(I) calibration figure, DEM against theory.

Each function takes loaded data (``analysis.post.h5io.read``) and a ``theory.Rheology`` and
returns a matplotlib Figure whose footer names the scene, fidelity and numerics that
produced it (from the HDF5 attributes).  Nothing here reads the config.
"""
from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

import theory
from analysis.science import compare


def provenance(attrs_list) -> str:
    """One line naming scene(s), fidelity, E, dt_factor and the LAMMPS version of the inputs."""
    if isinstance(attrs_list, dict):
        attrs_list = [attrs_list]
    def uniq(key, fmt="{}"):
        vals = []
        for a in attrs_list:
            v = a.get(key)
            if v is None:
                continue
            s = fmt.format(v) if not isinstance(v, str) else v
            if s not in vals:
                vals.append(s)
        return ",".join(vals) if vals else "?"
    return (f"scene {uniq('scene')}, fidelity {uniq('fidelity')} (E = {uniq('E', '{:.3g}')} Pa, "
            f"dt_factor {uniq('dt_factor', '{:g}')}), width {uniq('width_d', '{:g}')} d, "
            f"seed {uniq('seed')}, LAMMPS {uniq('lammps_version')}")


def _footer(fig, text, rh=None, width=None):
    import textwrap

    if rh is not None:
        text += f"\ntheory: mu0 = {rh.mu0:.3f}, beta = {rh.beta:.3f}, nu = {rh.nu:.3f}"
    width = width or int(17 * fig.get_figwidth())
    text = "\n".join(textwrap.fill(line, width) for line in text.split("\n"))
    fig.text(0.01, 0.005, text, fontsize=6.5, va="bottom", ha="left", color="0.35")


def figure3(cases, rh: theory.Rheology, n_full=compare.FULL_MODES):
    """v_COM(t) per thickness: DEM solid, Eq. 11 dashed, full series dotted.

    ``cases``: list of (com datasets, attrs).  Returns (fig, rows) with the error rows.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    rows = []
    order = sorted(range(len(cases)), key=lambda i: float(cases[i][1]["h"]))
    colors = plt.cm.viridis(np.linspace(0.0, 0.85, max(len(cases), 1)))
    for k, i in enumerate(order):
        com, attrs = cases[i]
        r = compare.com_velocity_errors(com, attrs, rh, n_full=n_full)
        rows.append(r)
        c = colors[k]
        lab = f"h = {r['h_d']:g} d ({r['h']:.2f} m)"
        ax.plot(r["t"], r["v_dem"], "-", color=c, lw=1.4, label=f"{lab}: DEM")
        ax.plot(r["t"], r["v_eq11"], "--", color=c, lw=1.2, label="Eq. 11" if k == 0 else None)
        ax.plot(r["t"], r["v_full"], ":", color=c, lw=1.5, label=f"series ({n_full} modes)" if k == 0 else None)
    thetas = sorted({float(a["theta"]) for _, a in cases})
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$v_{COM}$ [m/s]")
    ax.set_title(r"Figure 3: COM velocity on the slope, $\theta$ = " + ", ".join(f"{t:g}" for t in thetas) + "°")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.2)
    _footer(fig, provenance([a for _, a in cases]), rh)
    return fig, compare.error_table(rows)


def figure4(com, prof, attrs, rh: theory.Rheology, times_rel=(0.0, 0.25, 0.5, 0.75, 1.0, 1.25)):
    """vx(y) on the flat plane at several times: DEM solid, Eq. 16 dashed, solve_flat dotted.

    Both theories start from the DEM profile nearest the stage switch (depth rescaled to the
    dilated flowing layer, see ``compare.exit_profile``), so the figure tests the deceleration.
    """
    fp = compare.flat_profiles(com, prof, attrs, rh, times_rel)
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, len(fp["t_rel"])))
    for k, tr in enumerate(fp["t_rel"]):
        c = colors[k]
        ax.plot(fp["v_dem"][k], fp["y_dem"], "-", color=c, lw=1.4, label=f"t - t_s = {tr:.2f} s")
        ax.plot(fp["v_eq16"][k], fp["y_th"], "--", color=c, lw=1.1)
        ax.plot(fp["v_solver"][k], fp["y_solver"], ":", color=c, lw=1.5)
    h = float(attrs["h"])
    ax.set_ylim(h * 1.02, -0.05 * h)
    ax.set_xlim(left=-0.1)
    ax.set_xlabel(r"$v_x$ [m/s]")
    ax.set_ylabel("depth below the flowing surface y [m]")
    ax.plot([], [], "k-", label="DEM")
    ax.plot([], [], "k--", label="Eq. 16 (+ locking)")
    ax.plot([], [], "k:", label="solve_flat (locking)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"Figure 4: deceleration on the flat plane, h = {float(attrs['h_d']):g} d, "
                 f"θ = {float(attrs['theta']):g}°", fontsize=10)
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.2)
    _footer(fig, provenance(attrs) + f"; t_s = DEM snapshot at {fp['exit_time']:.2f} s "
            f"(switch at {fp['t_switch']:.2f} s)", rh)
    return fig, fp


def figure5(cases, rh: theory.Rheology, solver=True):
    """Lbar_COM against eps/(mu0 g): DEM points vs Eq. 19 line, Eq. 18 and the solver.

    DEM points use the measured exit kinetic energy; Eq. 18 and solver points are placed at
    their own predicted exit energy.  Returns (fig, rows).
    """
    rows = [compare.runout_comparison(com, attrs, rh, solver=solver) for com, attrs in cases]
    fig, ax = plt.subplots(figsize=(5.6, 5.0))
    xs = [r["x_measured"] for r in rows] + [r["x_pred"] for r in rows]
    xmax = 1.1 * max([x for x in xs if math.isfinite(x)] + [1e-3])
    ax.plot([0, xmax], [0, xmax], "k-", lw=1, label="Eq. 19: ε/(μ0 g)")
    ax.plot([r["x_measured"] for r in rows], [r["dem_L_flat"] for r in rows], "o", ms=7, color="C0", label="DEM")
    ax.plot([r["x_pred"] for r in rows], [r["eq18"] for r in rows], "s", mfc="none", color="C1",
            label="Eq. 18 (one mode + locking)")
    if solver:
        ax.plot([r["x_pred"] for r in rows], [r["solver_L_flat"] for r in rows], "x", color="C2",
                label="numerical solver")
    for r in rows:
        ax.annotate(r["case"], (r["x_measured"], r["dem_L_flat"]), fontsize=6, xytext=(3, -8),
                    textcoords="offset points")
    ax.set_xlabel(r"$\epsilon_s^k / (\mu_0 g)$ [m]")
    ax.set_ylabel(r"$\bar L_{COM}$ [m]")
    ax.set_xlim(0, xmax)
    ax.set_ylim(0, xmax)
    ax.set_title("Figure 5: distance on the flat plane", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.2)
    _footer(fig, provenance([a for _, a in cases]) + "\nDEM ε = translational KE per unit mass at the switch "
            "(includes fluctuations)", rh)
    return fig, rows


def figure_mu_of_I(cal, cases):
    """mu(I): bulk points per depth (small), per-case means with errors, Eq. 5 fit, saturating fit."""
    from analysis.science.calibration import mu_saturating

    fig, ax = plt.subplots(figsize=(5.8, 4.6))
    colors = plt.cm.coolwarm(np.linspace(0, 1, max(len(cases), 1)))
    Imax = 0.0
    for c, col in zip(sorted(cases, key=lambda c: (c.theta, c.h)), colors):
        mu = math.tan(math.radians(c.theta))
        Ib = c.I[c.bulk]
        Imax = max(Imax, float(np.nanmax(Ib)))
        ax.plot(Ib, c.mu[c.bulk], ".", color=col, ms=4, alpha=0.6)
        ax.errorbar([c.I_mean], [mu], xerr=[c.I_err], fmt="o", color=col, ms=7, mec="k",
                    label=f"θ = {c.theta:g}°, h = {c.h_d:g} d")
    Ig = np.linspace(0, 1.3 * Imax, 200)
    ax.plot(Ig, cal.mu0 + cal.beta * Ig, "k-",
            label=f"Eq. 5: μ0 = {cal.mu0:.3f} ± {cal.mu0_err:.3f}, β = {cal.beta:.2f} ± {cal.beta_err:.2f}")
    s = cal.saturating
    if s.get("ok"):
        Ip = Ig[Ig > 0]
        ax.plot(Ip, mu_saturating(Ip, s["mu_s"], s["mu_2"], s["I0"]), "--", color="0.4",
                label=f"saturating: μs = {s['mu_s']:.3f}, μ2 = {s['mu_2']:.2f}, I0 = {s['I0']:.2g}")
    ax.set_xlabel("I (Eq. 4)")
    ax.set_ylabel(r"μ = τ/N (= tan θ)")
    ax.set_xlim(0, 1.3 * Imax)
    ax.set_title(f"μ(I) from steady flows (bulk: {cal.settings['n_top_d']:g} d below the surface "
                 f"to {cal.settings['n_base_d']:g} d above the base)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.2)
    _footer(fig, provenance([c.attrs for c in cases]) + f"; ν = {cal.nu:.3f} ± {cal.nu_err:.3f}")
    return fig


# ----------------------------------------------------------------------------- file-level entry points
def _load(paths):
    from analysis.post.h5io import read

    return [read(p) for p in paths]


def _rheology(path):
    from analysis.science.calibration import load_rheology

    return load_rheology(path)


def make_calibration(com_paths, profile_paths, json_path, figure_path, table_path=None):
    """Calibrate mu(I) from steady cases; write rheology.json, the mu(I) figure and a per-case table."""
    import json

    from analysis.science.calibration import calibrate_files

    cal, cases = calibrate_files(list(zip(com_paths, profile_paths)))
    with open(json_path, "w") as fh:
        json.dump(cal.to_json(), fh, indent=2)
    fig = figure_mu_of_I(cal, cases)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    if table_path is not None:
        compare.write_table(cal.cases, csv_path=table_path)
    print(json.dumps({k: getattr(cal, k) for k in ("mu0", "mu0_err", "beta", "beta_err", "nu", "nu_err")}))
    return cal


def make_figure3(com_paths, rheology_path, figure_path, csv_path, md_path):
    rh = _rheology(rheology_path)
    fig, rows = figure3(_load(com_paths), rh)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    compare.write_table(rows, csv_path, md_path)
    for r in rows:
        print(r)
    return rows


def make_figure4(com_path, profile_path, rheology_path, figure_path):
    from analysis.post.h5io import read

    rh = _rheology(rheology_path)
    com, _ = read(com_path)
    prof, attrs = read(profile_path)
    fig, _ = figure4(com, prof, attrs, rh)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)


FIG5_COLUMNS = ("scene", "case", "theta", "H_com", "h_d", "dem_eps", "eps_pred", "solver_eps", "dem_L_flat",
                "eq19_measured_eps", "eq19_pred_eps", "eq18", "solver_L_flat", "ratio_dem_eq19_measured_eps",
                "ratio_dem_eq19_pred_eps", "ratio_dem_eq18", "ratio_dem_solver_L_flat", "dem_v_exit",
                "v_exit_eq11", "v_exit_eq25", "ratio_vexit_eq11", "ratio_vexit_eq25", "dem_t_switch",
                "t_s_eq12", "note")


def make_figure5(com_paths, rheology_path, figure_path, csv_path, md_path):
    rh = _rheology(rheology_path)
    fig, rows = figure5(_load(com_paths), rh)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    table = [{k: r.get(k) for k in FIG5_COLUMNS} for r in rows]
    compare.write_table(table, csv_path, md_path)
    for r in table:
        print(r)
    return table


# ----------------------------------------------------------------------------- workflow selection
