"""The incline-against-plane-shear comparison (analysis.science.calibration.incline_vs_shear)."""
import math

import numpy as np
import pytest

from analysis.science.calibration import incline_vs_shear as ivs

SAT = {"mu_s": 0.26, "mu_2": 0.64, "I0": 0.23}
PHI = {"phi_max": 0.81, "a": 0.26}


def _fits(cov_scale=0.0):
    return {"mu": {"saturating": {"params": dict(SAT), "cov": (cov_scale * np.eye(3)).tolist()}},
            "phi_linear": {"params": dict(PHI), "cov": (cov_scale * np.eye(2)).tolist()}}


def _case(theta, I, nu, name="h24_theta17"):
    return {"case": name, "h_d": "24", "theta": str(theta), "fidelity": "repose", "I_mean": str(I),
            "I_err": "0.0", "nu_mean": str(nu), "nu_err": "0.0", "I_bulk_min": str(0.9 * I),
            "I_bulk_max": str(1.2 * I)}


def test_inverse_saturating_by_hand():
    # mu = 0.26 + 0.38 / (1 + 0.23 / I) = 0.45  <=>  1 + 0.23 / I = 0.38 / 0.19 = 2  <=>  I = 0.23
    assert ivs.inverse_saturating(0.45, **SAT) == pytest.approx(0.23, rel=1e-12)


@pytest.mark.parametrize("mu", [0.26, 0.2, 0.64, 0.7])
def test_inverse_saturating_refuses_mu_outside_the_law(mu):
    with pytest.raises(ValueError, match="outside the saturating law"):
        ivs.inverse_saturating(mu, **SAT)


def test_an_incline_on_the_shear_law_gives_no_difference():
    theta = 19.0
    mu = math.tan(math.radians(theta))
    # the I and phi at which the law has mu = tan(theta), computed by hand from the closed form
    I = SAT["I0"] * (mu - SAT["mu_s"]) / (SAT["mu_2"] - mu)
    nu = PHI["phi_max"] - PHI["a"] * I
    row = ivs.compare_rows([_case(theta, I, nu)], _fits(), [{"I": "0.01", "mu": "0.27", "mu_ci95": "0.001"}])[0]
    assert row["I_ratio"] == pytest.approx(1.0, abs=1e-9)
    assert row["dmu"] == pytest.approx(0.0, abs=1e-9)
    assert row["dphi"] == pytest.approx(0.0, abs=1e-12)
    assert row["dphi_at_I_shear"] == pytest.approx(0.0, abs=1e-12)
    assert row["point_I"] == pytest.approx(0.01)


def test_a_faster_incline_shows_the_friction_gap_and_its_error():
    theta = 17.0
    mu = math.tan(math.radians(theta))
    I = 0.044
    row = ivs.compare_rows([_case(theta, I, 0.80)], _fits(1e-6), [{"I": "0.0375", "mu": "0.318", "mu_ci95": "0.004"},
                                                                 {"I": "0.063", "mu": "0.343", "mu_ci95": "0.004"}])[0]
    expected = SAT["mu_s"] + (SAT["mu_2"] - SAT["mu_s"]) / (1 + SAT["I0"] / I) - mu
    assert row["dmu"] == pytest.approx(expected, rel=1e-9)
    assert row["dmu"] > 0.01 and row["I_ratio"] > 1.3
    assert 0 < row["dmu_err"] < 0.01  # from the covariance only (I_err = 0)
    # the largest plane-shear point not above the incline's I, and its excess over tan(theta)
    assert row["point_I"] == pytest.approx(0.0375)
    # at plane shear's I the grains would be denser by a (I_mean - I_shear)
    I_s = SAT["I0"] * (mu - SAT["mu_s"]) / (SAT["mu_2"] - mu)
    assert row["dphi_at_I_shear"] == pytest.approx(PHI["a"] * (I - I_s), rel=1e-9)
    assert row["point_excess"] == pytest.approx(0.318 - mu)


def test_tracked_tables_regenerate(tmp_path):
    import csv
    import json

    rows = ivs.compare_rows(ivs._read_csv(ivs.CASES), json.loads(ivs.FITS.read_text()), ivs._read_csv(ivs.SUMMARY))
    ivs.write(rows, tmp_path / "t")
    with open(tmp_path / "t.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(ivs._read_csv(ivs.CASES))
    assert "I_mean / I_shear" in (tmp_path / "t.md").read_text()
    by_case = json.loads((tmp_path / "t.json").read_text())
    assert by_case[rows[0]["case"]]["dmu"] == pytest.approx(rows[0]["dmu"])
