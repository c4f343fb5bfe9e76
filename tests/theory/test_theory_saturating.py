"""The saturating mu(I) law (theory.saturating): its tangent, steady state and limits, each against
something computed independently (brentq inversions, quadrature of the momentum balance, the
paper's series)."""
import math

import numpy as np
import pytest
from scipy import integrate, optimize

import theory as th
from theory.saturating import SaturatingLaw, steady_com_velocity, steady_profile

LAW = SaturatingLaw(mu_s=0.2635, mu_2=0.641, I0=0.230, nu=0.79)
G, D = 9.81, 0.1


def test_inverse_and_steady_inertial_number_by_brentq():
    for theta in (16.0, 19.0, 25.0):
        t = math.tan(math.radians(theta))
        i_num = optimize.brentq(lambda i: float(LAW.friction(i)) - t, 1e-12, 1e3, xtol=1e-15)
        assert LAW.steady_inertial_number(theta) == pytest.approx(i_num, rel=1e-10)
        assert LAW.inertial_number(t) == pytest.approx(i_num, rel=1e-10)


def test_tangent_touches_the_law_and_lies_above_it():
    for i_t in (0.0, 0.01, 0.08, 0.3):
        rh = LAW.tangent(i_t)
        assert rh.mu0 + rh.beta * i_t == pytest.approx(LAW.friction(i_t), rel=1e-14)
        dmu = (LAW.friction(i_t + 1e-6) - LAW.friction(max(i_t - 1e-6, 0.0))) / (i_t + 1e-6 - max(i_t - 1e-6, 0.0))
        assert rh.beta == pytest.approx(dmu, rel=1e-5)
        i = np.linspace(0.0, 1.0, 101)
        assert np.all(rh.mu0 + rh.beta * i >= LAW.friction(i) - 1e-14)  # concave law
    flat = LAW.tangent(0.0)
    assert flat.mu0 == LAW.mu_s and flat.beta == pytest.approx((LAW.mu_2 - LAW.mu_s) / LAW.I0)


@pytest.mark.parametrize("slip", [0.0, 1.5])
def test_tangent_at_theta_gives_the_exact_steady_state_through_the_series(slip):
    law = SaturatingLaw(LAW.mu_s, LAW.mu_2, LAW.I0, LAW.nu, slip_length_d=slip)
    for h, theta in ((2.4, 17.0), (9.7, 21.0)):
        rh = law.tangent_at_theta(theta)
        assert th.steady_com_velocity(h, D, theta, rh, G) == pytest.approx(
            steady_com_velocity(h, D, theta, law, G), rel=1e-12)
        y = np.linspace(0.0, h, 7)
        np.testing.assert_allclose(th.steady_profile(y, h, D, theta, rh, G), steady_profile(y, h, D, theta, law, G),
                                   rtol=1e-12)


def test_steady_state_against_quadrature_of_the_momentum_balance():
    """Integrate gamma_dot(y) = I(tan th) sqrt(N(y)/rho_p)/d, N = nu rho_p g cos(th) y, from the base up."""
    h, theta = 4.7, 19.0
    t = math.tan(math.radians(theta))
    i_th = optimize.brentq(lambda i: float(LAW.friction(i)) - t, 1e-12, 1e3, xtol=1e-15)

    def gdot(y):
        return i_th * math.sqrt(LAW.nu * G * math.cos(math.radians(theta)) * y) / D

    def v(y):
        return integrate.quad(gdot, y, h, epsabs=0, epsrel=1e-12)[0]

    vcom = integrate.quad(v, 0.0, h, epsabs=0, epsrel=1e-10)[0] / h
    assert steady_com_velocity(h, D, theta, LAW, G) == pytest.approx(vcom, rel=1e-8)
    assert steady_profile(0.3 * h, h, D, theta, LAW, G) == pytest.approx(v(0.3 * h), rel=1e-8)


def test_linear_limit_large_I0():
    """mu_2 = mu_s + beta I0 with I0 -> inf is the paper's Eq. 5: the steady state converges to it as 1/I0."""
    mu0, beta, h, theta = 0.27, 0.8, 4.7, 19.0
    ref = th.steady_com_velocity(h, D, theta, th.Rheology(mu0=mu0, beta=beta, nu=0.79), G)
    errs = []
    for i0 in (10.0, 100.0, 1000.0):
        law = SaturatingLaw(mu_s=mu0, mu_2=mu0 + beta * i0, I0=i0, nu=0.79)
        errs.append(abs(steady_com_velocity(h, D, theta, law, G) / ref - 1.0))
    assert errs[2] < 1e-3 and errs[0] / errs[1] == pytest.approx(10.0, rel=0.05)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="mu_2 must be > mu_s"):
        SaturatingLaw(mu_s=0.3, mu_2=0.3, I0=0.2, nu=0.8)
    with pytest.raises(ValueError, match="I0 must be > 0"):
        SaturatingLaw(mu_s=0.3, mu_2=0.6, I0=0.0, nu=0.8)
    with pytest.raises(ValueError, match="steady flow needs mu_s < tan"):
        LAW.steady_inertial_number(10.0)
    with pytest.raises(ValueError, match="steady flow needs"):
        LAW.steady_inertial_number(40.0)
