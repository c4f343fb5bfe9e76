"""Basal slip from the base's own kinematics (analysis.science.calibration.basal_slip) on tiny synthetic
steady flows (the theory's profile with a Navier base, measured by calibration.measure), and the
comparison of the calibrations on the tracked tables (compare_sources)."""
from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from analysis.science import calibration as cal
from analysis.science.calibration import basal_slip
from make_fixtures import D, G, RHO_P, steady_case

ROOT = Path(__file__).resolve().parents[1]


def _rows(thetas=(17.0, 19.0, 21.0), h_ds=(24, 48)):
    rng = np.random.default_rng(0)
    cases = [cal.measure_case(*steady_case(th, h_d=h, noise_v=0.0, noise_nu=0.0, rng=rng))
             for h in h_ds for th in thetas]
    c = cal.calibrate(cases)
    return c, cases, basal_slip.basal_rows(c.cases, c.nu, RHO_P, D, G)


def test_stresses_and_slip_length_of_the_measured_base():
    c, cases, rows = _rows()
    for r, m in zip(rows, cases):
        th = math.radians(r["theta"])
        assert r["N_b"] == pytest.approx(RHO_P * G * math.cos(th) * r["h_flow_d"] * D * c.nu, rel=1e-12)
        assert r["tau_b"] / r["N_b"] == pytest.approx(math.tan(th), rel=1e-12)  # steady: mu = tan(theta) at the base
        assert r["u_first"] == m.u_first and r["gd_base"] == m.gd_base_local
        assert r["ell_local_d"] == pytest.approx(m.u_first / m.gd_base_local / D, rel=1e-12)
        assert r["S"] == pytest.approx(m.u_first / math.sqrt(r["N_b"] / RHO_P), rel=1e-12)


def _synthetic(ell, thetas=(17.0, 19.0, 21.0, 17.0, 19.0, 21.0)):
    rows = []
    for i, (th, e) in enumerate(zip(thetas, ell)):
        gd = 3.0 + i
        rows.append({"in_fit": True, "theta": th, "h_d": 24.0 if i < 3 else 48.0, "ell_local_d": e,
                     "ell_local_d_err": 0.02 * e, "u_first": e * D * gd, "gd_base": gd, "mu_b": math.tan(math.radians(th)),
                     "S": 0.1 + 0.5 * (math.tan(math.radians(th)) - 0.29), "S_err": 0.002})
    return rows


def test_one_slip_length_is_recovered_and_called_constant():
    law = basal_slip.fit_slip_length(_synthetic([1.5] * 6))
    assert law["ell_d"] == pytest.approx(1.5, rel=1e-12) and law["constant"] is True
    grow = basal_slip.fit_slip_length(_synthetic([1.0, 1.3, 1.6, 1.0, 1.3, 1.6]))
    assert grow["constant"] is False and "NOT" in grow["verdict"]


def test_friction_law_of_the_base_is_recovered():
    law = basal_slip.fit_wall_friction(_synthetic([1.5] * 6))
    # S = 0.1 + 0.5 (mu - 0.29)  <=>  mu = (0.29 - 0.2) + 2 S
    assert law["b_w"] == pytest.approx(2.0, rel=1e-9) and law["mu_w"] == pytest.approx(0.09, rel=1e-9)
    N = 5e4
    assert basal_slip.predicted_slip(law, 19.0, N, RHO_P) == pytest.approx(
        (0.1 + 0.5 * (math.tan(math.radians(19.0)) - 0.29)) * math.sqrt(N / RHO_P), rel=1e-9)


def test_comparison_of_the_calibrations_on_the_tracked_tables(tmp_path):
    from analysis.science.calibration import compare_sources

    for rel in ("docs/paper/rheology.json", "docs/plane_shear/rheology.json", "docs/plane_shear/fits.json",
                "docs/paper/tables/fig3_ensemble.csv", "docs/paper/tables/fig3_errors.csv"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    assert compare_sources.main([str(tmp_path)]) == 0
    import csv

    rows = list(csv.DictReader(open(tmp_path / "docs/paper/tables/fig3_vinf_by_calibration.csv")))
    ens = {r["group"]: r for r in csv.DictReader(open(tmp_path / "docs/paper/tables/fig3_ensemble.csv"))}
    assert len(rows) == len(ens)
    for r in rows:
        # the series with the tangent at the plateau's I and the closed form of the saturating law: one steady state
        assert float(r["v_shear_saturating_theta_paper"]) == pytest.approx(float(r["v_shear_saturating_exact"]),
                                                                           rel=1e-9)
        # the incline's paper law recomputed here is the figure's own theory column (4 significant digits)
        assert float(r["v_incline_paper"]) == pytest.approx(float(ens[r["group"]]["v_inf_paper"]), rel=2e-3)
        assert float(r["v_incline_paper_sd"]) > 0
    for name in ("calibration_comparison.md",):
        assert (tmp_path / "docs/plane_shear" / name).read_text().count("| shear_") >= 2
