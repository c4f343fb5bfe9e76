"""Eqs. 12-19: exit time, exit energy, threshold thickness, flat-plane distance."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import integrate, optimize

import theory as th

RH = th.Rheology()
H, D, TH = 100.0, 0.1, 35.0


def eq12_rhs(ts, h, d, theta, rh, g=9.81):
    """int_0^ts v_COM dt of Eq. 11, by quadrature (no cancellation for ts << T)."""
    B = th.B_coefficient(theta, rh)
    T = th.acceleration_time(h, d, theta, rh, g)
    vinf = 0.4 * B * math.sqrt(g) * h**1.5 / d
    t1 = min(ts, 40 * T)  # beyond 40 T the integrand is vinf to 1e-17
    q = integrate.quad(lambda t: vinf * -math.expm1(-t / T), 0, t1, epsrel=1e-13, limit=200)[0]
    return q + vinf * (ts - t1)


@pytest.mark.parametrize("h", [0.05, 1.0, 3.7, 30.0, 3000.0])
def test_exit_time_solves_eq12(h):
    ts = th.slope_exit_time(H, h, D, TH, RH)
    assert eq12_rhs(ts, h, D, TH, RH) == pytest.approx(H / math.sin(math.radians(TH)), rel=1e-10)


def test_exit_time_limits():
    hthr = th.threshold_thickness(H, D, TH, RH)
    # t_s << T (thick): Eq. 12 -> (1/5) B sqrt(g) h^1.5 t_s^2 / (d T); corrections O(t_s/T)
    for f, tol in ((30, 0.06), (300, 0.006)):
        h = f * hthr
        a, b = th.slope_exit_time(H, h, D, TH, RH), th.slope_exit_time_short(H, h, D, TH, RH)
        ratio_T = b / th.acceleration_time(h, D, TH, RH)
        assert abs(a / b - 1) < tol and abs(a / b - 1) < ratio_T  # error below t_s/T
    # t_s >> T (thin): t_s = T + H/(sin th v_inf) up to exp(-t_s/T)
    h = 0.05 * hthr
    a, b = th.slope_exit_time(H, h, D, TH, RH), th.slope_exit_time_steady(H, h, D, TH, RH)
    assert a == pytest.approx(b, rel=1e-12)
    # and the short-time form independent of h (Eq. 14 discussion)
    assert th.slope_exit_time_short(H, 10.0, D, TH, RH) == pytest.approx(th.slope_exit_time_short(H, 99.0, D, TH, RH))


def test_exit_energy_limits_eq13_eq14():
    hthr = th.threshold_thickness(H, D, TH, RH)
    thin = 0.05 * hthr
    assert th.exit_kinetic_energy(H, thin, D, TH, RH) == pytest.approx(
        th.exit_kinetic_energy_steady(thin, D, TH, RH), rel=1e-12)
    thick = 1000 * hthr
    assert th.exit_kinetic_energy(H, thick, D, TH, RH) == pytest.approx(
        th.exit_kinetic_energy_short(H, TH, RH), rel=2e-3)
    # energy = (1/2h) int v_s^2 dy of the exit profile (independent quadrature)
    h = 2.0
    q = integrate.quad(lambda y: th.exit_velocity_profile(y, H, h, D, TH, RH) ** 2, 0, h)[0] / (2 * h)
    assert th.exit_kinetic_energy(H, h, D, TH, RH) == pytest.approx(q, rel=1e-10)


def test_threshold_thickness_definition():
    hthr = th.threshold_thickness(H, D, TH, RH)
    # Eq. 15 is where the two limiting energies (Eqs. 13, 14) coincide ...
    assert th.exit_kinetic_energy_steady(hthr, D, TH, RH) == pytest.approx(th.exit_kinetic_energy_short(H, TH, RH), rel=1e-12)
    # ... which is where the t_s << T form of Eq. 12 gives t_s = T; the exact Eq. 12 gives u - 1 + e^-u = 1/2
    T = th.acceleration_time(hthr, D, TH, RH)
    assert th.slope_exit_time_short(H, hthr, D, TH, RH) == pytest.approx(T, rel=1e-12)
    u = optimize.brentq(lambda u: u - 1 + math.exp(-u) - 0.5, 0.1, 5)
    assert th.slope_exit_time(H, hthr, D, TH, RH) / T == pytest.approx(u, rel=1e-10)
    assert round(u, 2) == 1.20
    # exact t_s = T at h = (e/2)^(1/3) h_thr
    h1 = (math.e / 2) ** (1 / 3) * hthr
    assert th.slope_exit_time(H, h1, D, TH, RH) == pytest.approx(th.acceleration_time(h1, D, TH, RH), rel=1e-10)


def test_lock_time_and_layer_distance_eq16_17():
    vs, Tb, mu0, g = 12.0, 3.0, 0.55, 9.81
    tf = th.lock_delay(vs, Tb, mu0, g)
    assert vs * math.exp(-tf / Tb) - mu0 * g * tf == pytest.approx(0.0, abs=1e-12)
    ref_tf = optimize.brentq(lambda t: vs * math.exp(-t / Tb) - mu0 * g * t, 0, vs / (mu0 * g))
    assert tf == pytest.approx(ref_tf, rel=1e-12)
    q = integrate.quad(lambda t: vs * math.exp(-t / Tb) - mu0 * g * t, 0, ref_tf)[0]
    assert th.layer_distance(vs, Tb, mu0, g) == pytest.approx(q, rel=1e-12)
    # tiny a = v_s/(mu0 g Tbar): no cancellation; tends to v_s^2 / (2 mu0 g)
    vs = 1e-6
    assert th.layer_distance(vs, 1e3, mu0, g) == pytest.approx(vs**2 / (2 * mu0 * g), rel=1e-6)


def test_flat_distance_is_depth_integral():
    h = 4.0
    vt = th.exit_surface_velocity(H, h, D, TH, RH)
    Tb = th.flat_transient_time(h, D, TH, RH)
    assert Tb == pytest.approx(th.acceleration_time(h, D, TH, RH) * math.sqrt(math.cos(math.radians(TH))))
    q = integrate.quad(lambda y: th.layer_distance(vt * (1 - (y / h) ** 1.5), Tb, RH.mu0), 0, h, epsabs=1e-12)[0] / h
    assert th.flat_distance(H, h, D, TH, RH) == pytest.approx(q, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(H=st.floats(1.0, 1e4), h=st.floats(0.01, 1e3), theta=st.floats(29.5, 60.0), mu0=st.floats(0.1, 0.55))
def test_property_eq19_bounds_eq18(H, h, theta, mu0):
    rh = th.Rheology(mu0=mu0)
    theta = max(theta, rh.repose_angle + 0.5)
    L18 = th.flat_distance(H, h, D, theta, rh)
    L19 = th.braking_distance(th.exit_kinetic_energy(H, h, D, theta, rh), mu0)
    assert 0 < L18 <= L19 * (1 + 1e-12)


def test_flat_solver_limits_and_bound():
    # thick slide: Tbar >> stopping time, so Eq. 16 -> uniform deceleration, all three agree
    rh = th.Rheology()
    h = 200.0
    vt = th.exit_surface_velocity(H, h, D, TH, rh)
    s = th.solve_flat(lambda y: vt * (1 - (y / h) ** 1.5), h, D, rh, n_nodes=100, n_steps=2000)
    L18 = th.flat_distance(H, h, D, TH, rh)
    L19 = th.braking_distance(th.exit_kinetic_energy(H, h, D, TH, rh), rh.mu0)
    assert s.L_com == pytest.approx(L18, rel=2e-3)
    assert s.L_com <= L19
    # locking proceeds from the base up and everything stops before v_max/(mu0 g)
    order = s.t_lock[:-1]
    assert np.all(np.diff(order) <= 1e-12)
    assert s.t_stop <= vt / (rh.mu0 * 9.81)


def test_flat_solver_converges_under_refinement():
    rh = th.Rheology(mu0=0.3)
    h, theta = 2.0, 20.0
    vt = th.exit_surface_velocity(50.0, h, D, theta, rh)
    v0 = lambda y: vt * (1 - (y / h) ** 1.5)  # noqa: E731
    L = [th.solve_flat(v0, h, D, rh, n_nodes=n, n_steps=20 * n).L_com for n in (40, 80, 160)]
    e1, e2 = abs(L[0] - L[1]), abs(L[1] - L[2])
    assert e2 < e1 / 2.5  # at least ~1.3 order; measured ~2 (docs/theory_accuracy.md)
    assert L[2] <= th.braking_distance(th.exit_kinetic_energy(50.0, h, D, theta, rh), 0.3)
