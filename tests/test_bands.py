"""Confidence bands on theory curves (analysis.science.bands.theory_band, Model.band)."""
from __future__ import annotations

import numpy as np
import pytest

import theory
from analysis.science.bands import theory_band
from analysis.science.models import Model

X = np.linspace(0.0, 0.2, 21)
P = {"mu0": 0.26, "beta": 0.9}
C = np.array([[1e-4, -3e-4], [-3e-4, 4e-3]])


def line(p):
    return p["mu0"] + p["beta"] * X


@pytest.mark.parametrize("method", ["linear", "sample"])
def test_band_contains_the_central_curve(method):
    b = theory_band(line, P, C, method=method)
    np.testing.assert_allclose(b.central, line(P))
    assert np.all(b.lo <= b.central) and np.all(b.central <= b.hi)


def test_linear_band_is_the_exact_propagation_for_a_linear_function():
    b = theory_band(line, P, C, method="linear")
    sd = np.sqrt(C[0, 0] + X**2 * C[1, 1] + 2 * X * C[0, 1])
    np.testing.assert_allclose(b.sd, sd, rtol=1e-9)
    np.testing.assert_allclose(b.hi - b.central, sd, rtol=1e-6)  # 1 sigma by default


def test_sampled_band_agrees_with_the_linear_one():
    lin = theory_band(line, P, C, method="linear")
    smp = theory_band(line, P, C, method="sample", n_samples=4000, seed=3)
    np.testing.assert_allclose(smp.sd, lin.sd, rtol=0.06)
    np.testing.assert_allclose(smp.hi - smp.lo, 2 * lin.sd, rtol=0.08)


@pytest.mark.parametrize("method", ["linear", "sample"])
def test_band_widens_with_the_covariance(method):
    narrow = theory_band(line, P, C, method=method, n_samples=2000)
    wide = theory_band(line, P, 4 * C, method=method, n_samples=2000)
    assert np.all(wide.hi - wide.lo >= narrow.hi - narrow.lo)
    np.testing.assert_allclose(wide.sd, 2 * narrow.sd, rtol=1e-6 if method == "linear" else 1e-6)


def test_zero_covariance_gives_no_width_and_bad_input_is_refused():
    b = theory_band(line, P, np.zeros((2, 2)))
    np.testing.assert_array_equal(b.lo, b.hi)
    with pytest.raises(ValueError, match="shape"):
        theory_band(line, P, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="method"):
        theory_band(line, P, C, method="bootstrap")


def test_sampling_rejects_draws_outside_the_domain():
    # slip length 0.05 +- 0.1: about 30 % of the draws would be negative
    def f(p):
        return np.array([p["slip_length_d"]])

    b = theory_band(f, {"slip_length_d": 0.05}, [[0.01]], method="sample", n_samples=1000)
    assert 200 < b.n_rejected < 400 and b.lo[0] >= 0.0


def test_model_band_of_a_theory_curve():
    m = Model("slip", {"mu0": 0.26, "beta": 0.9, "nu": 0.8, "slip_length_d": 2.0},
              np.diag([1e-5, 1e-4, 1e-6, 0.01]))
    t = np.linspace(0, 30, 31)
    b = m.band(lambda rh: theory.com_velocity(t, 2.4, 0.1, 17.0, rh, 9.81, n_modes=1))
    np.testing.assert_allclose(b.central, theory.com_velocity(t, 2.4, 0.1, 17.0, m.rheology(), 9.81))
    assert b.sd[0] == 0.0 and np.all(b.sd[1:] > 0) and np.all(b.lo <= b.central)


# ---------------------------------------------------------------- calibration 1σ with the fit-form spread


@pytest.mark.parametrize("method,rtol", [("linear", 1e-9), ("sample", 0.05)])
def test_calibration_band_of_a_linear_quantity_is_the_analytic_propagation(method, rtol):
    from analysis.science.bands import calibration_band

    form = {"mu0": 0.27, "beta": 0.8}
    b = calibration_band(line, P, C, form_params=form, method=method, n_samples=6000, seed=5)
    sd_cov = np.sqrt(C[0, 0] + X**2 * C[1, 1] + 2 * X * C[0, 1])  # a^T C a with a = (1, x)
    delta = (0.27 - 0.26) + (0.8 - 0.9) * X
    np.testing.assert_allclose(b.sd_cov, sd_cov, rtol=rtol)
    np.testing.assert_allclose(b.form_delta, delta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(b.sd, np.hypot(b.sd_cov, delta), rtol=1e-12)
    np.testing.assert_allclose(b.hi - b.lo, 2 * b.sd, rtol=1e-12)


def test_model_band_carries_the_other_form_through_the_theory():
    from analysis.science.models import model_band

    m = Model("paper", {"mu0": 0.27, "beta": 0.8, "nu": 0.79}, np.diag([1e-6, 1e-4, 1e-6]))
    form = Model("saturating_form", {"mu0": 0.289, "beta": 0.904, "nu": 0.79}, np.zeros((3, 3)))

    def v(rh):
        return theory.steady_com_velocity(4.8, 0.1, 17.0, rh)

    b = model_band(v, m, form)
    assert float(b.form_delta) == pytest.approx(v(form.rheology()) - v(m.rheology()), rel=1e-12)
    assert float(b.sd) > float(b.sd_cov) > 0
    assert np.isnan(model_band(v, m).form_delta) and float(model_band(v, m).sd) == pytest.approx(float(b.sd_cov))


def test_model_band_of_a_loaded_file_carries_the_form_spread(tmp_path):
    import json

    from analysis.science.models import load_models

    block = {"parameters": ["mu0", "beta", "nu"], "mu0": 0.27, "beta": 0.8, "nu": 0.79,
             "cov": np.diag([1e-6, 1e-4, 1e-6]).tolist()}
    alt = {"form": "saturating", "model": {"mu0": 0.289, "beta": 0.904, "nu": 0.79}}
    (tmp_path / "r.json").write_text(json.dumps({"models": {"paper": block}, "form_alternative": alt}))
    m = load_models(tmp_path / "r.json")["paper"]

    def v(rh):
        return theory.steady_com_velocity(4.8, 0.1, 17.0, rh)

    b, bare = m.band(v), m.band(v, with_form=False)
    delta = v(theory.Rheology(mu0=0.289, beta=0.904, nu=0.79)) - v(m.rheology())
    assert float(b.form_delta) == pytest.approx(delta, rel=1e-12)
    assert float(b.sd) == pytest.approx(np.hypot(float(bare.sd), delta), rel=1e-12)
    # z of the 1σ level (0.682689492) is 1 to 1e-9
    assert float(b.hi - b.central) == pytest.approx(np.hypot(float(bare.hi - bare.central), delta), rel=1e-8)
    assert bare.form_delta is None
