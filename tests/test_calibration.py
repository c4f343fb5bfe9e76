"""mu(I) calibration (analysis.science.calibration) on synthetic steady profiles from theory."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "fixtures"))

import theory  # noqa: E402
from analysis.science import calibration as cal  # noqa: E402
from make_fixtures import D, G, RHO_P, TRUE_RHEOLOGY, steady_case  # noqa: E402

THETAS = (17.0, 18.0, 19.0, 20.0, 22.0)


def _cases(seed, noise_v=0.03, thetas=THETAS, h_ds=(24,), rh=TRUE_RHEOLOGY):
    rng = np.random.default_rng(seed)
    out = []
    for h_d in h_ds:
        for th in thetas:
            com, prof, attrs = steady_case(th, h_d=h_d, noise_v=noise_v, rng=rng, rh=rh)
            out.append(cal.measure_case(com, prof, attrs))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_fit_recovers_mu0_beta_within_3_sigma(seed):
    c = cal.calibrate(_cases(seed))
    true = TRUE_RHEOLOGY
    assert abs(c.mu0 - true.mu0) < 3 * c.mu0_err, (c.mu0, c.mu0_err)
    assert abs(c.beta - true.beta) < 3 * c.beta_err, (c.beta, c.beta_err)
    assert abs(c.nu - true.nu) < 3 * c.nu_err + 1e-12, (c.nu, c.nu_err)
    # the error bars are informative, not huge
    assert c.mu0_err < 0.01 and c.beta_err < 0.05


def test_fit_recovers_other_rheology_two_thicknesses():
    rh = theory.Rheology(mu0=0.3, beta=0.6, nu=0.75)
    c = cal.calibrate(_cases(7, thetas=(18.5, 20.0, 22.0), h_ds=(20, 30), rh=rh))
    assert abs(c.mu0 - rh.mu0) < 3 * c.mu0_err
    assert abs(c.beta - rh.beta) < 3 * c.beta_err
    j = c.to_json()
    assert j["angles_deg"] == [18.5, 20.0, 22.0] and j["thicknesses_d"] == [20.0, 30.0]


def test_noise_free_bias_is_small():
    c = cal.calibrate(_cases(0, noise_v=0.0))
    assert c.mu0 == pytest.approx(TRUE_RHEOLOGY.mu0, abs=2e-3)
    assert c.beta == pytest.approx(TRUE_RHEOLOGY.beta, rel=0.02)


def test_stresses_and_inertial_number_of_bagnold_profile():
    com, prof, attrs = steady_case(20.0, noise_v=0.0, noise_nu=0.0)
    m = cal.measure_case(com, prof, attrs)
    th = math.radians(20.0)
    inside = prof["y"] > 0
    np.testing.assert_allclose(m.N[inside], TRUE_RHEOLOGY.nu * RHO_P * G * math.cos(th) * prof["y"][inside], rtol=1e-12)
    np.testing.assert_allclose(m.mu[inside], math.tan(th), rtol=1e-12)
    I_true = (math.tan(th) - TRUE_RHEOLOGY.mu0) / TRUE_RHEOLOGY.beta  # uniform in a Bagnold flow
    np.testing.assert_allclose(m.I[m.bulk], I_true, rtol=0.02)
    # bulk excludes 3 d at the surface and 3 d at the base
    yb = prof["y"][m.bulk]
    assert yb.min() >= 3 * D and yb.max() <= attrs["h"] - 3 * D
    assert m.y_top == pytest.approx(0.0, abs=D / 2)


def test_shear_rate_exact_for_linear_profile():
    y = np.arange(20) * 0.1
    v = 5.0 - 2.0 * y
    np.testing.assert_allclose(cal.shear_rate(y, v, 5), 2.0, rtol=1e-12)
    with pytest.raises(ValueError):
        cal.shear_rate(y, v, 4)


def test_steady_start_and_snapshot_selection():
    t = np.arange(0, 30, 0.1)
    v = 2.0 * (1 - np.exp(-t / 3.0))
    t0 = cal.steady_start(t, v, tol=0.05, final_window_s=3.0)
    # 2 (1 - e^{-t/3}) within 5 % of ~2: t > 3 ln 20 ~ 9 s
    assert 8.5 < t0 < 9.5
    idx = cal.select_snapshots(np.arange(0, 30, 1.0), t0)
    assert idx[0] == 9 and idx[-1] == 29
    assert list(cal.select_snapshots(np.arange(5.0), 100.0, min_snapshots=3)) == [2, 3, 4]


def test_saturating_fit_and_linear_range():
    rng = np.random.default_rng(3)
    I = np.linspace(0.01, 0.5, 60)
    mu = cal.mu_saturating(I, 0.25, 0.7, 0.3)
    Inoisy = I * (1 + 0.01 * rng.standard_normal(I.size))
    s = cal.fit_saturating(Inoisy, mu)
    assert s["ok"]
    assert abs(s["mu_s"] - 0.25) < 3 * s["mu_s_err"] + 1e-3
    assert abs(s["I0"] - 0.3) < 3 * s["I0_err"] + 1e-2
    lin = {"mu0": 0.25, "beta": 0.45 / 0.3}  # tangent at I = 0
    lo, hi = cal.linear_range(lin, {"ok": True, "mu_s": 0.25, "mu_2": 0.7, "I0": 0.3}, tol=0.01)
    # tangent minus saturating law = 1.5 I^2/(0.3 + I) <= 0.01  ->  I <~ 0.047
    assert lo == pytest.approx(1e-4) and 0.04 < hi < 0.055


def test_calibration_needs_two_angles():
    with pytest.raises(ValueError, match="angles"):
        cal.calibrate(_cases(0, thetas=(20.0,)))


def test_rheology_json_roundtrip(tmp_path):
    c = cal.calibrate(_cases(0))
    p = tmp_path / "rheology.json"
    p.write_text(json.dumps(c.to_json()))
    rh = cal.load_rheology(p)
    assert isinstance(rh, theory.Rheology) and rh.mu0 == pytest.approx(c.mu0)
    j = json.loads(p.read_text())
    for key in ("mu0", "beta", "nu", "mu0_err", "beta_err", "nu_err", "angles_deg", "thicknesses_d",
                "saturating", "linear_range_I", "cases", "settings"):
        assert key in j
    assert j["settings"]["n_top_d"] == 3.0 and j["settings"]["n_base_d"] == 3.0
