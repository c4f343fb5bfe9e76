"""Eq. 8 series, Table 1, Eqs. 10-11: against the paper, exact relations and the numerical solver."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import integrate, optimize, special

import theory as th
from tolerances import CLOSED_FORM_RTOL

RH = th.Rheology()


def airy_zeros_Jm13(n):
    """Independent zeros of J_{-1/3}: J_{-1/3}(zeta) = sqrt3/(2 sqrt x) (sqrt3 Ai(-x) + Bi(-x)), zeta = 2/3 x^{3/2}."""
    f = lambda x: math.sqrt(3) * special.airy(-x)[0] + special.airy(-x)[2]  # noqa: E731
    xs = np.linspace(1e-3, 60.0, 60001)
    fx = f(xs)
    roots = [optimize.brentq(f, xs[i], xs[i + 1], xtol=1e-15) for i in np.nonzero(np.sign(fx[:-1]) != np.sign(fx[1:]))[0]]
    return (2.0 / 3.0) * np.array(roots[:n]) ** 1.5


def test_kappa_against_airy_zeros():
    k = th.kappa(40)
    ref = airy_zeros_Jm13(40)
    assert len(ref) == 40
    np.testing.assert_allclose(k, ref, rtol=1e-12)


def test_table1_kappa_and_time_ratios():
    k = th.kappa(3)
    assert [round(x, 2) for x in k] == [1.87, 4.99, 8.12]
    T = [th.acceleration_time(3.0, 0.1, 35.0, RH, n=n) for n in (1, 2, 3)]
    assert round(T[1] / T[0], 2) == 0.14
    assert round(T[2] / T[0], 3) == 0.053


def test_acceleration_time_formula_eq8_9():
    h, d, theta, g = 7.0, 0.05, 33.0, 9.7
    C = 16 * math.sqrt(RH.nu) / (9 * RH.beta * math.sqrt(math.cos(math.radians(theta))))
    for n in (1, 4):
        expect = C * h**1.5 / (th.kappa(n)[-1] ** 2 * math.sqrt(g) * d)
        assert th.acceleration_time(h, d, theta, RH, g, n=n) == pytest.approx(expect, rel=CLOSED_FORM_RTOL)


def test_modes_orthogonal_in_L2():
    h = 2.0
    f = lambda y, i: th.mode_shapes(y, h, 6)[..., i]  # noqa: E731
    for i in range(6):
        for j in range(i, 6):
            val = integrate.quad(lambda y: f(y, i) * f(y, j), 0, h, limit=200, epsabs=1e-12)[0]
            norm = 0.375 * th.kappa(6)[i] ** 2 * special.jv(2 / 3, th.kappa(6)[i]) ** 2
            assert val == pytest.approx(norm if i == j else 0.0, abs=1e-9)


def test_paper_orthogonality_relation_stress_modes():
    # int_0^h sqrt(y) J_2/3(k_i (y/h)^3/4) J_2/3(k_j (y/h)^3/4) dy ~ delta_ij (printed under Eq. 9)
    h = 3.0
    k = th.kappa(4)
    J = lambda y, kk: special.jv(2 / 3, kk * (y / h) ** 0.75)  # noqa: E731
    off = integrate.quad(lambda y: math.sqrt(y) * J(y, k[0]) * J(y, k[2]), 0, h, epsabs=1e-13)[0]
    diag = integrate.quad(lambda y: math.sqrt(y) * J(y, k[0]) ** 2, 0, h)[0]
    assert abs(off) < 1e-9 * diag


def test_bn_at_rest_closed_form():
    # b_n = -8 B sqrt(g) / (3 d kappa_n^2 J_2/3(kappa_n)) from self-adjointness (derived in theory/modes.py docs)
    h, d, theta, g = 4.0, 0.1, 36.0, 9.81
    b = th.series_coefficients(h, d, theta, RH, g, None, 30)
    k = th.kappa(30)
    B = th.B_coefficient(theta, RH)
    np.testing.assert_allclose(b, -8 * B * math.sqrt(g) / (3 * d * k**2 * special.jv(2 / 3, k)), rtol=1e-9)


def test_series_reproduces_initial_profile():
    h, d, theta = 3.0, 0.1, 35.0
    v0 = lambda y: 5.0 * (1 - (y / h) ** 2)  # noqa: E731
    y = np.linspace(0, h, 41)
    v = th.velocity_profile(y, 0.0, h, d, theta, RH, v0=v0, n_modes=60)
    np.testing.assert_allclose(v, v0(y), atol=2e-3 * 5.0)


def test_steady_limit():
    h, d, theta = 3.0, 0.1, 35.0
    y = np.linspace(0, h, 11)
    T = th.acceleration_time(h, d, theta, RH)
    v = th.velocity_profile(y, 60 * T, h, d, theta, RH)
    np.testing.assert_allclose(v, th.steady_profile(y, h, d, theta, RH), rtol=1e-12, atol=1e-12)
    B = th.B_coefficient(theta, RH)
    assert th.steady_profile(0.0, h, d, theta, RH) == pytest.approx(2 / 3 * B * math.sqrt(9.81) * h**1.5 / d)


CASES = [
    # h, d, theta, rheology, v0 (as fraction/shape)
    (5.0, 0.1, 35.0, th.Rheology(), None),
    (1.0, 0.02, 30.0, th.Rheology(mu0=0.3, beta=0.4, nu=0.6), None),
    (20.0, 0.1, 40.0, th.Rheology(), "half_bagnold"),
    (2.0, 0.05, 25.0, th.Rheology(mu0=0.3), "parabola"),
]


@pytest.mark.parametrize("h,d,theta,rh,kind", CASES)
def test_series_matches_numerical_solver(h, d, theta, rh, kind):
    if kind == "half_bagnold":
        v0 = lambda y: 0.5 * th.steady_profile(y, h, d, theta, rh)  # noqa: E731
    elif kind == "parabola":
        vt = th.steady_velocity_scale(h, d, theta, rh)
        v0 = lambda y: 1.3 * vt * (1 - (y / h) ** 2)  # noqa: E731
    else:
        v0 = None
    T = th.acceleration_time(h, d, theta, rh)
    t = T * np.array([0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    sol = th.solve_slope(t, h, d, theta, rh, v0=v0, n_nodes=400)
    ser = th.velocity_profile(sol.y[:, None], t[None, :], h, d, theta, rh, v0=v0, n_modes=50)
    rel = np.abs(sol.v - ser).max(axis=0) / np.abs(ser).max(axis=0)
    assert rel.max() <= 1e-4, rel
    # COM: exact depth average of the series vs the solver's finite-volume average
    com = th.mode_series(h, d, theta, rh, v0=v0, n_modes=50).com(t)
    np.testing.assert_allclose(sol.com, com, rtol=1e-4)


def test_solver_second_order_in_space():
    h, d, theta = 5.0, 0.1, 35.0
    T = th.acceleration_time(h, d, theta, RH)
    t = np.array([0.1, 1.0]) * T
    errs = []
    for n in (50, 100):
        s = th.solve_slope(t, h, d, theta, RH, n_nodes=n)
        ser = th.velocity_profile(s.y[:, None], t[None, :], h, d, theta, RH)
        errs.append(np.abs(s.v - ser).max())
    order = math.log2(errs[0] / errs[1])
    assert order > 1.8


def test_com_velocity_eq11_and_series():
    h, d, theta = 4.0, 0.1, 35.0
    T = th.acceleration_time(h, d, theta, RH)
    B = th.B_coefficient(theta, RH)
    t = np.array([0.3, 1.0, 3.0]) * T
    eq11 = 0.4 * B * math.sqrt(9.81) * h**1.5 / 0.1 * (1 - np.exp(-t / T))
    np.testing.assert_allclose(th.com_velocity(t, h, d, theta, RH), eq11, rtol=CLOSED_FORM_RTOL)
    # series COM = numerical depth average of the series profile
    full = th.com_velocity(t, h, d, theta, RH, n_modes=40)
    ser = th.mode_series(h, d, theta, RH, n_modes=40)
    for ti, c in zip(t, full):
        q = integrate.quad(lambda y: ser.velocity(y, ti), 0, h, limit=200)[0] / h
        assert c == pytest.approx(q, rel=1e-8)
    # one-mode Eq. 11 is only approximate: it differs from the series, by less than 10 %
    assert np.all(np.abs(eq11 / full - 1) < 0.1) and np.any(np.abs(eq11 / full - 1) > 1e-4)


def test_grid_and_broadcast_paths_agree():
    h, d, theta = 4.0, 0.1, 35.0
    y = np.linspace(0, h, 7)
    t = np.linspace(0, 5, 5)
    a = th.velocity_profile(y[:, None], t[None, :], h, d, theta, RH)
    yy, tt = np.meshgrid(y, t, indexing="ij")
    b = th.velocity_profile(yy, tt, h, d, theta, RH)
    np.testing.assert_allclose(a, b, rtol=CLOSED_FORM_RTOL, atol=1e-13)


params = dict(
    h=st.floats(0.2, 50.0),
    theta=st.floats(31.0, 60.0),
    tau=st.floats(0.01, 5.0),
    frac=st.floats(0.0, 1.0),
)


@settings(max_examples=30, deadline=None)
@given(**params)
def test_property_positive_monotone_bc(h, theta, tau, frac):
    d = 0.1
    T = th.acceleration_time(h, d, theta, RH)
    t = np.array([tau, tau * 1.1]) * T
    y = np.array([0.0, frac * h, h])
    v = th.velocity_profile(y[:, None], t[None, :], h, d, theta, RH, n_modes=50)
    vmax = th.steady_velocity_scale(h, d, theta, RH)
    tol = 1e-8 * vmax
    assert np.all(v[:2] > 0)
    assert np.all(v[:2, 1] >= v[:2, 0] - tol)  # accelerates from rest (max principle)
    assert np.all(v <= vmax + tol)
    assert np.all(np.abs(v[2]) <= 1e-10 * vmax)  # v(h) = 0
    # zero stress at the surface: sqrt(y) dv/dy is O(y) -> shrinks 10x when y shrinks 10x
    def stress(e):
        yy = np.array([e, 2 * e]) * h
        vv = th.velocity_profile(yy, t[0], h, d, theta, RH, n_modes=50)
        return math.sqrt(e * h) * abs(vv[1] - vv[0]) / (e * h)
    s1, s2 = stress(1e-3), stress(1e-4)
    assert s2 < 0.2 * s1 + 1e-12 * vmax


@settings(max_examples=40, deadline=None)
@given(h=st.floats(0.1, 100.0), r=st.floats(1.01, 3.0), theta=st.floats(30.0, 60.0), t=st.floats(0.01, 1e3))
def test_property_com_monotone_in_h_and_t(h, r, theta, t):
    a = th.com_velocity(t, h, 0.1, theta, RH)
    assert a > 0
    assert th.com_velocity(t, h * r, 0.1, theta, RH) >= a
    assert th.com_velocity(t * r, h, 0.1, theta, RH) >= a
