"""Bad input: clear ValueError naming the parameter and the condition."""
import numpy as np
import pytest

import theory as th

RH = th.Rheology()


@pytest.mark.parametrize("call,match", [
    (lambda: th.acceleration_time(1.0, 0.1, 15.0, RH), r"theta=15°: acceleration needs sin\(theta\) > mu0\*cos\(theta\) \(theta > 28.81° for mu0=0.55\)"),
    (lambda: th.steady_profile(0.0, -1.0, 0.1, 35.0, RH), r"h must be > 0, got -1"),
    (lambda: th.velocity_profile(0.0, 1.0, 1.0, 0.1, 35.0, RH, n_modes=0), r"n_modes must be >= 1"),
    (lambda: th.com_velocity(1.0, 1.0, 0.1, 35.0, RH, n_modes=0), r"n_modes must be >= 1"),
    (lambda: th.velocity_profile(1.5, 1.0, 1.0, 0.1, 35.0, RH), r"y must lie in \[0, h\]"),
    (lambda: th.steady_profile(-0.1, 1.0, 0.1, 35.0, RH), r"y must lie in \[0, h\]"),
    (lambda: th.velocity_profile(0.5, -1.0, 1.0, 0.1, 35.0, RH), r"t must be >= 0"),
    (lambda: th.acceleration_time(1.0, 0.0, 35.0, RH), r"d must be > 0"),
    (lambda: th.acceleration_time(1.0, 0.1, 95.0, RH), r"theta"),
    (lambda: th.acceleration_time(1.0, 0.1, np.array([35.0, 20.0]), RH), r"theta=\[20.0\]°"),
    (lambda: th.slope_exit_time(0.0, 1.0, 0.1, 35.0, RH), r"H_com must be > 0"),
    (lambda: th.threshold_thickness(100.0, 0.1, 25.0, RH), r"acceleration needs"),
    (lambda: th.spread_length(-1.0), r"V must be > 0"),
    (lambda: th.spread_length(1.0, alpha_thr=0.0), r"alpha_thr"),
    (lambda: th.runout(100.0, 1e6, mu0=0.0), r"mu0 must be > 0"),
    (lambda: th.max_com_velocity(100.0, 20.0), r"theta > 28.81°"),
    (lambda: th.braking_distance(-1.0, 0.5), r"eps must be >= 0"),
    (lambda: th.Rheology(mu0=-0.1), r"mu0 must be > 0"),
    (lambda: th.Rheology(nu=1.5), r"nu must satisfy 0 < nu < 1"),
    (lambda: th.Rheology(beta=0.0), r"beta must be > 0"),
    (lambda: RH.inertial_number(1.0, -5.0, 0.1, 2500.0), r"pressure must be > 0"),
    (lambda: RH.friction(-0.1), r"I must be >= 0"),
    (lambda: th.acceleration_time(1.0, 0.1, 35.0, "sand"), r"rh must be a theory.Rheology"),
    (lambda: th.velocity_profile(0.0, 1.0, 1.0, 0.1, 35.0, RH, v0=3.0), r"v0 must be a callable"),
    (lambda: th.velocity_profile(0.0, 1.0, 1.0, 0.1, 35.0, RH, v0=lambda y: np.nan * y), r"v0\(y\) must return finite"),
    (lambda: th.steady_profile(0.0, float("nan"), 0.1, 35.0, RH), r"h must be finite"),
    (lambda: th.solve_flat(lambda y: -1.0 + 0 * y, 1.0, 0.1, RH), r"v0 must be >= 0"),
])
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_rheology_eq4_eq5():
    I = RH.inertial_number(10.0, 2500.0 * 9.81 * 1.0, 0.01, 2500.0)
    assert I == pytest.approx(10.0 * 0.01 / np.sqrt(9.81))
    assert RH.friction(I) == pytest.approx(0.55 + 0.5 * I)
    with pytest.raises(Exception):
        RH.mu0 = 0.3  # frozen
