"""Plane shear against the incline calibration, from tracked files only (no DEM run):

    python -m analysis.science.calibration.compare_sources

reads ``docs/paper/rheology.json`` (incline), ``docs/plane_shear/rheology.json`` (plane shear),
``docs/paper/tables/fig3_ensemble.csv`` and ``fig3_errors.csv`` (the Figure 3 plateaus) and writes

* ``docs/plane_shear/calibration_comparison.{csv,md}``: the parameters of each calibration, ± 1σ;
* ``docs/paper/tables/fig3_vinf_by_calibration.{csv,md}``: v_inf of every Figure 3 plateau, DEM
  (mean over seeds, 95 % Student-t half-width) against the steady theory of each calibration, each
  with its 1σ = calibration covariance ⊕ fit-form spread (``bands.model_band``, linear propagation);
* ``docs/paper/tables/basal_slip.{csv,md}``: the base's kinematics of every steady flow and the two
  slip laws fitted on them (``basal_slip``).

Theory of a plateau: ``theory.steady_com_velocity(h_flow, d, theta)`` with h_flow = m / nu, m the
mass thickness of the seeds (h_flow of fig3_errors.csv times the incline nu it was computed with).
Columns: ``incline_*`` (the incline file: the paper's law and its figures' slip law), ``shear_linear_*``
and ``shear_saturating_*`` (the plane-shear law of that form, the saturating one as its tangent at
I_ref, with the slip laws refitted to the incline's measured slip velocities: ``sources``),
``shear_saturating_theta_*`` (the same law as its tangent at the plateaus' own steady I, when
the Figure 3 plateaus share one angle: exact for the steady state, slip laws refitted with it),
``shear_saturating_exact`` (the saturating law's closed-form steady state at the plateau's own I,
``theory.saturating``; 1σ of its three parameters and nu, sampled: 400 draws), ``shear_basal`` (the
plane-shear law (tangent at the plateaus' I) with the Navier slip length the base shows, law 1 of ``basal_slip``: not fitted to
any velocity).  The tracked Figure 3 tables hold no plateau slip velocity u_b: the slip laws are tested
through v_inf only.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

import theory
from analysis.science import ensemble
from analysis.science.bands import calibration_band
from analysis.science.calibration import basal_slip, sources
from analysis.science.models import PAPER, SLIP, Model, model_band
from analysis.science.tables import write_table
from theory.saturating import SaturatingLaw
from theory.saturating import steady_com_velocity as sat_vcom

AIM = 0.05


def _models(block: dict) -> dict:
    return {k: Model.from_json(k, v) for k, v in block["models"].items()}


def calibrations(incline: dict, shear: dict, tangent_theta=None) -> dict:
    """{name: {"models", "form" (other form or None), "slip" (figures' slip model), "file"}}."""
    from analysis.science.models import FORM

    out = {}
    inc_form = None
    sat = incline.get("saturating") or {}
    rng = (incline.get("settings") or {}).get("I_range_data")
    if sat.get("ok") and rng:
        I = np.linspace(float(rng[0]), float(rng[1]), 200)
        f = (float(sat["mu_2"]) - float(sat["mu_s"])) * I / (float(sat["I0"]) + I)
        inc_form = Model(FORM, {"mu0": float(sat["mu_s"]), "beta": float(np.sum(I * f) / np.sum(I * I)),
                                "nu": float(incline["nu"])}, np.zeros((3, 3)))
    out["incline"] = {"models": _models(incline), "form": inc_form, "slip": incline.get("figure_slip_model", SLIP),
                      "file": incline}
    variants = [("linear", "shear_linear", None), ("saturating", "shear_saturating", None)]
    if tangent_theta is not None:
        variants.append(("saturating", "shear_saturating_theta", tangent_theta))
    for form, name, ang in variants:
        th = sources.theory_rheology(incline, {"form": form, "tangent_theta": ang}, shear)
        fm = Model.from_json(FORM, th["form_alternative"]["model"])
        out[name] = {"models": _models(th), "form": fm, "slip": th["figure_slip_model"], "file": th}
    return out


def parameter_rows(cals: dict, shear: dict, law1: dict) -> list[dict]:
    rows = []
    for name, c in cals.items():
        p = c["models"][PAPER]
        e = p.errors
        f = c["file"]
        src = f.get("calibration_source", {})
        r = {"calibration": name, "what": src.get("what", "steady incline flows, linear fit of Eq. 5"),
             "mu0": p.params["mu0"], "mu0_err": e["mu0"], "beta": p.params["beta"], "beta_err": e["beta"],
             "nu": p.params["nu"], "nu_err": e["nu"]}
        if name == "incline":
            lin, sat = f["linear"], f.get("saturating") or {}
            r.update(chi2_dof=lin.get("chi2_dof"), I_range=f"{f['settings']['I_range_data'][0]:.3g}–"
                     f"{f['settings']['I_range_data'][1]:.3g}",
                     mu_s=sat.get("mu_s"), mu_s_err=sat.get("mu_s_err"), mu_2=sat.get("mu_2"),
                     mu_2_err=sat.get("mu_2_err"), I0=sat.get("I0"), I0_err=sat.get("I0_err"))
        else:
            fits = shear["forms"]
            sfit = fits["saturating"]
            r.update(I_range=f"{shear['I_range_measured'][0]:.3g}–{shear['I_range_measured'][1]:.3g}",
                     mu_s=sfit["fit"]["mu_s"], mu_s_err=sfit["fit_stderr"]["mu_s"], mu_2=sfit["fit"]["mu_2"],
                     mu_2_err=sfit["fit_stderr"]["mu_2"], I0=sfit["fit"]["I0"], I0_err=sfit["fit_stderr"]["I0"],
                     chi2_dof=c.get("chi2_dof"))
        for m in (SLIP, "slip_proportional"):
            if m in c["models"]:
                mm = c["models"][m]
                k = "slip_length_d" if m == SLIP else "slip_ratio"
                r[k], r[f"{k}_err"] = mm.params[k], mm.errors[k]
        r["figure_slip_model"] = c["slip"]
        rows.append(r)
    rows.append({"calibration": "base kinematics (law 1)", "what": law1["verdict"], "slip_length_d": law1["ell_d"],
                 "slip_length_d_err": law1["ell_d_err"]})
    return rows


def fig3_rows(tables: Path, cals: dict, shear: dict, law1: dict, d=0.1, g=9.81) -> list[dict]:
    ens = list(_read(tables / "fig3_ensemble.csv"))
    errs = list(_read(tables / "fig3_errors.csv"))
    nu_inc = cals["incline"]["models"][PAPER].params["nu"]
    sh = cals.get("shear_saturating_theta") or cals[f"shear_{shear.get('chosen', 'saturating')}"]
    sfit = shear["forms"]["saturating"]
    ph = shear["phi_linear"]
    rows = []
    for r in ens:
        th = float(r["theta"])
        seeds = [e for e in errs if e["group"] == r["group"] and e["scene"] == r["scene"]]
        mass_h = float(np.mean([float(e["h_flow"]) for e in seeds])) * nu_inc
        n = int(r["n_seeds"])
        v_dem, sem = float(r["v_inf_mean"]), float(r["v_inf_sem"])
        out = {"scene": r["scene"], "group": r["group"], "h_d": float(r["h_d"]), "theta": th, "n_seeds": n,
               "mass_h": mass_h, "v_inf_dem": v_dem, "v_inf_dem_half95": ensemble.t_halfwidth(sem, n)}

        def vinf(rh):
            return float(theory.steady_com_velocity(mass_h / rh.nu, d, th, rh, g))

        cols = {}
        for name, c in cals.items():
            slip = c["models"][c["slip"]]
            cols[f"{name}_paper"] = model_band(vinf, c["models"][PAPER], c["form"])
            cols[f"{name}_slip"] = model_band(vinf, slip, c["form"], mass_h=mass_h, d=d)
        # the saturating law's exact steady state at this plateau's I (no slip)
        p0 = {"mu_s": sfit["fit"]["mu_s"], "mu_2": sfit["fit"]["mu_2"], "I0": sfit["fit"]["I0"],
              "nu": sh["models"][PAPER].params["nu"]}
        C = np.zeros((4, 4))
        C[:3, :3] = np.asarray(sfit["fit_cov"], float)
        C[3, 3] = sh["models"][PAPER].errors["nu"] ** 2
        I_t = sh["file"]["calibration_source"]["I_t"]  # nu = phi(I_t), as the tangent model's
        C[3, 3] = float(ph["stderr"]["phi_max"]) ** 2 + (I_t * float(ph["stderr"]["a"])) ** 2

        def exact(p):
            law = SaturatingLaw(p["mu_s"], p["mu_2"], p["I0"], p["nu"])
            return float(sat_vcom(mass_h / p["nu"], d, th, law, g))

        cols["shear_saturating_exact"] = calibration_band(exact, p0, C, method="sample", n_samples=400, seed=1,
                                                          bounds={"mu_s": (0, math.inf), "I0": (0, math.inf)})
        # plane-shear mu(I) + the Navier slip length the base shows (basal_slip law 1)
        pm = sh["models"][PAPER]
        Cb = np.zeros((4, 4))
        Cb[:3, :3] = pm.cov
        Cb[3, 3] = law1["ell_d_err"] ** 2
        mb = Model("shear_basal", {**pm.params, "slip_length_d": law1["ell_d"]}, Cb)
        cols["shear_basal"] = model_band(vinf, mb, sh["form"])
        for k, b in cols.items():
            v, sd = float(np.ravel(b.central)[0]), float(np.ravel(b.sd)[0])
            out[f"v_{k}"], out[f"v_{k}_sd"] = v, sd
            out[f"err_{k}"] = v / v_dem - 1.0
            out[f"within_aim_{k}"] = bool(abs(v / v_dem - 1.0) <= AIM)
        rows.append(out)
    return rows


def _read(path):
    import csv

    with open(path, newline="") as fh:
        yield from csv.DictReader(fh)


MODELS = ("incline_paper", "incline_slip", "shear_linear_paper", "shear_linear_slip", "shear_saturating_paper",
          "shear_saturating_slip", "shear_saturating_theta_paper", "shear_saturating_theta_slip",
          "shear_saturating_exact", "shear_basal")
MD_MODELS = ("incline_paper", "incline_slip", "shear_linear_paper", "shear_linear_slip", "shear_saturating_paper",
             "shear_saturating_theta_paper", "shear_saturating_theta_slip", "shear_basal")


def fig3_md(rows):
    out = []
    for r in rows:
        m = {"h [d], θ": f"{r['h_d']:g}, {r['theta']:g}°",
             "DEM v_inf (95 %)": f"{r['v_inf_dem']:.4g} ± {r['v_inf_dem_half95']:.2g}"}
        for k in MD_MODELS:
            m[k] = f"{r[f'v_{k}']:.4g} ± {r[f'v_{k}_sd']:.2g} ({100 * r[f'err_{k}']:+.1f} %)"
        out.append(m)
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(argv[0]) if argv else Path(".")
    incline = json.loads((root / "docs/paper/rheology.json").read_text())
    shear = json.loads((root / "docs/plane_shear/rheology.json").read_text())
    st = incline["settings"]
    d, rho_p = float(st["d"]), float(st["rho_p"])
    angles = sorted({float(r["theta"]) for r in _read(root / "docs/paper/tables/fig3_ensemble.csv")})
    cals = calibrations(incline, shear, angles[0] if len(angles) == 1 else None)
    chi = json.loads((root / "docs/plane_shear/fits.json").read_text())["mu"]
    for name, c in cals.items():
        if name != "incline":
            c["chi2_dof"] = chi[c["file"]["calibration_source"]["form"]]["chi2_dof"]
    brows = basal_slip.basal_rows(incline["cases"], incline["nu"], rho_p, d)
    law1, law2 = basal_slip.fit_slip_length(brows), basal_slip.fit_wall_friction(brows)
    cmd = "`python -m analysis.science.calibration.compare_sources`"
    write_table(parameter_rows(cals, shear, law1), root / "docs/plane_shear/calibration_comparison.csv",
                root / "docs/plane_shear/calibration_comparison.md",
                notes=[f"The calibrations of the theory, ± 1σ (written by {cmd} from docs/paper/rheology.json and "
                       "docs/plane_shear/rheology.json).  mu0, beta: the linear law the series gets (the saturating "
                       f"law as its tangent at I_ref = {shear['I_ref']:g}: J C J^T); nu: incline = bulk solid fraction "
                       "of the steady flows, plane shear = phi(I_ref) of phi = phi_max - a I; slip laws: fitted to the "
                       "incline's apparent slip velocities with each mu(I); chi2_dof of the mu(I) fit; I_range: the "
                       "measured I (below it mu0 / mu_s is extrapolated)."])
    rows = fig3_rows(root / "docs/paper/tables", cals, shear, law1, d, float(st.get("g", 9.81)))
    write_table(rows, root / "docs/paper/tables/fig3_vinf_by_calibration.csv",
                root / "docs/paper/tables/fig3_vinf_by_calibration.md", md_rows=fig3_md(rows),
                notes=[f"Steady v_inf of the Figure 3 plateaus, DEM against each calibration (written by {cmd}; "
                       "module docstring of analysis.science.calibration.compare_sources).",
                       "DEM: mean over seeds ± 95 % Student-t half-width (n − 1 degrees of freedom).  Theory: value ± "
                       "1σ (calibration covariance, linear propagation, ⊕ fit-form spread: linear against "
                       "saturating, or the incline's saturating fit linearised) (error v_theory / v_DEM − 1).",
                       "*_paper: the paper's law, no slip; *_slip: its figures' slip law; shear_saturating_exact: "
                       "closed-form steady state of the saturating law at the plateau's own I (sampled 1σ, no slip); "
                       "shear_basal: plane-shear law + the slip length the base shows (basal_slip law 1), not fitted "
                       "to any velocity.  The tracked tables hold no plateau slip velocity u_b: no direct test of "
                       "the slip velocity."])
    write_table(brows, root / "docs/paper/tables/basal_slip.csv", root / "docs/paper/tables/basal_slip.md",
                notes=[f"Basal slip from the base's own kinematics, per steady incline flow (written by {cmd}; "
                       "module docstring of analysis.science.calibration.basal_slip).",
                       f"Law 1 (Navier, u_first = ℓ γ̇_base): {law1['verdict']}.",
                       f"Law 2 (friction of the base, τ_b/N_b = μ_w + b_w S): μ_w = {law2['mu_w']:.4g}, "
                       f"b_w = {law2['b_w']:.4g}, χ²/dof = {law2['chi2_dof']:.3g} over {law2['n_flows']} flows.",
                       "Plane shear: a Lees–Edwards cell has no wall, so no slip is measured there."])
    (root / "docs/paper/tables/basal_slip_laws.json").write_text(json.dumps({"law1": law1, "law2": law2}, indent=1))
    for r in rows:
        print(r["group"], {k: round(r[f"err_{k}"], 4) for k in MODELS})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
