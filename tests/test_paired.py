"""Figure 5 paired (analysis.science.paired): the flat-plane model from a case's own exit state."""
from __future__ import annotations

import math

import numpy as np
import pytest


import theory
from analysis.science import compare_runout, paired
from make_fixtures import TRUE_RHEOLOGY, runout_case

RH = TRUE_RHEOLOGY


def test_eq18_from_a_bagnold_exit_profile_is_the_closed_form():
    """Eq. 18 from a sampled v_top [1 - (y/h)^{3/2}] (trapezoid over depths) against theory's Gauss quadrature."""
    h, d, v_top = 2.4, 0.1, 3.0
    w = np.linspace(0.0, 1.0, 801)
    y = h * w * w
    f = paired.flat_from_profile(y, v_top * (1 - (y / h) ** 1.5), h, d, RH)
    Tb = float(theory.C_coefficient(0.0, RH)) * h**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(9.81) * d)
    assert f["eq18"] == pytest.approx(float(theory.flat_distance_profile(v_top, h, Tb, RH.mu0)), rel=1e-4)
    assert f["v_mean"] == pytest.approx(0.6 * v_top, rel=1e-4)
    assert f["eps_mean_flow"] == pytest.approx(9.0 / 40.0 * v_top**2, rel=1e-4)
    # the solver decelerates the same profile with locking: below the plug's braking distance (Eq. 19)
    assert f["solver_L_flat"] < f["eps_mean_flow"] / (RH.mu0 * 9.81)


def test_exit_inertial_number_is_the_uniform_I_of_a_bagnold_profile():
    h, d, theta, nu, v_com = 2.4, 0.1, 20.0, 0.8, 2.0
    y = np.linspace(0.05, h - 0.05, 50) * 1.0
    v_top = v_com / 0.6
    gd = 1.5 * v_top * np.sqrt(y) / h**1.5  # |dv/dy| of v_top [1 - (y/h)^{3/2}]
    I = gd * d / np.sqrt(nu * 9.81 * math.cos(math.radians(theta)) * y)  # Eq. 4 with N = nu rho_p g cos(theta) y
    np.testing.assert_allclose(I, paired.exit_inertial_number(v_com, h, d, theta, nu), rtol=1e-12)


def test_pairing_a_case_with_its_own_exit_state_leaves_no_flat_error():
    """Synthetic 'DEM' = the solver of the paper's law: paired with that law's exit shape, the flat-plane
    error is the solver's discretisation only, and the slope error is zero."""
    com, attrs, s = runout_case(4.0)
    p = paired.paired_runout(com, attrs, RH)
    assert p["paired_source"].startswith("theory shape (paper)")
    assert abs(p["flat_error_solver"]) < 0.005 and abs(p["slope_error_eps"]) < 0.005
    assert p["paired_solver_L_flat"] == pytest.approx(s["L_flat"], rel=0.005)
    # a DEM leaving the slope 10 % faster with the same flat distance: the slope error shows it, the flat error
    # (the model started at the faster exit) is resolved negative
    meas = dict(compare_runout.measured_runout(com, attrs))
    meas["v_exit"] *= 1.1
    q = paired.paired_from_exit(meas, attrs, RH)
    assert q["slope_error_v_exit"] == pytest.approx(0.1, abs=0.005)
    assert q["flat_error_solver"] < -0.1
