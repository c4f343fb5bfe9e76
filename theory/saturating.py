"""The saturating mu(I) law (Jop, Forterre & Pouliquen 2006) beside the paper's linear Eq. 5.

    mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0 / I) = mu_s + (mu_2 - mu_s) I / (I0 + I)

The paper's series (Eq. 8) and the numerical solver need the linear law mu = mu0 + beta I (Eq. 5:
the momentum balance is then linear in v).  The saturating law enters them through its tangent
at an inertial number I_t (``SaturatingLaw.tangent``):

    beta(I_t) = mu'(I_t) = (mu_2 - mu_s) I0 / (I0 + I_t)^2,
    mu0(I_t)  = mu(I_t) - beta(I_t) I_t = mu_s + (mu_2 - mu_s) I_t^2 / (I0 + I_t)^2.

Which I_t, and what it is exact for:

* Steady flow on a slope (Eq. 3 with dv/dt = 0): tau/N = tan(theta) at every depth, so a local
  law gives one inertial number through the layer, I_theta = I0 (tan th - mu_s) / (mu_2 - tan th)
  (``steady_inertial_number``), and the Bagnold profile of Eq. 8 with that I for *any* mu(I):

      v(y) = (2/3) A (h^{3/2} - y^{3/2}) + u_slip,   A = I_theta sqrt(nu g cos th) / d,

  v_COM = A sqrt(h) (2 h / 5 + ell) with the Navier slip u_slip = ell A sqrt(h)
  (``steady_com_velocity``, closed form).  The tangent at I_theta (``tangent_at_theta``) has the
  same I_theta, hence the same steady profile: exact at steady state.  During the start-up
  (I from 0 to I_theta) the tangent differs from the law (its mu0 > mu_s): an approximation whose
  size is the fit-form spread of the prediction.
* Flat plane, stopping (I -> 0): the tangent at I = 0, mu0 = mu_s, beta = (mu_2 - mu_s) / I0.

Units: SI; angles in degrees; y is depth below the free surface [m].  No project imports, no I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _checks as ck
from .rheology import Rheology


@dataclass(frozen=True)
class SaturatingLaw:
    """mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0 / I) (dimensionless), with the solid fraction nu.

    mu_s > 0 the quasi-static friction (I -> 0), mu_2 > mu_s the limit at I -> inf, I0 > 0 the
    inertial number of half saturation; nu in (0, 1) the solid fraction the theory uses;
    slip_length_d >= 0 a Navier slip length in grain diameters (as ``theory.Rheology``).
    """

    mu_s: float
    mu_2: float
    I0: float
    nu: float
    slip_length_d: float = 0.0

    def __post_init__(self):
        for name in ("mu_s", "mu_2", "I0", "nu", "slip_length_d"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name} must be a real number, got {v!r}")
            if not math.isfinite(float(v)):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if not self.mu_s > 0:
            raise ValueError(f"mu_s must be > 0, got {self.mu_s}")
        if not self.mu_2 > self.mu_s:
            raise ValueError(f"mu_2 must be > mu_s (a rising law), got mu_2={self.mu_2}, mu_s={self.mu_s}")
        if not self.I0 > 0:
            raise ValueError(f"I0 must be > 0, got {self.I0}")
        if not 0 < self.nu < 1:
            raise ValueError(f"nu must satisfy 0 < nu < 1 (solid fraction), got {self.nu}")
        if not self.slip_length_d >= 0:
            raise ValueError(f"slip_length_d must be >= 0, got {self.slip_length_d}")

    def friction(self, I):
        """mu(I) (dimensionless), I >= 0."""
        i = ck.nonnegative("I", I)
        return ck.out(self.mu_s + (self.mu_2 - self.mu_s) * i / (self.I0 + i))

    def slope(self, I):
        """d mu / d I = (mu_2 - mu_s) I0 / (I0 + I)^2 (dimensionless), I >= 0."""
        i = ck.nonnegative("I", I)
        return ck.out((self.mu_2 - self.mu_s) * self.I0 / (self.I0 + i) ** 2)

    def inertial_number(self, mu):
        """The inverse law I(mu) = I0 (mu - mu_s) / (mu_2 - mu), for mu_s <= mu < mu_2."""
        m = ck.as_float("mu", mu)
        if np.any((m < self.mu_s) | (m >= self.mu_2)):
            raise ValueError(f"mu must satisfy mu_s = {self.mu_s:g} <= mu < mu_2 = {self.mu_2:g}, got {ck._fmt(m)}")
        return ck.out(self.I0 * (m - self.mu_s) / (self.mu_2 - m))

    def steady_inertial_number(self, theta):
        """I_theta of steady flow at slope theta [deg]: mu(I_theta) = tan(theta); needs mu_s < tan th < mu_2."""
        th = ck.as_float("theta", theta)
        if np.any((th <= 0) | (th >= 90)):
            raise ValueError(f"theta must satisfy 0° < theta < 90°, got {ck._fmt(th)}")
        t = np.tan(np.radians(th))
        if np.any((t <= self.mu_s) | (t >= self.mu_2)):
            raise ValueError(f"steady flow needs mu_s < tan(theta) < mu_2 (theta between "
                             f"{math.degrees(math.atan(self.mu_s)):.4g}° and {math.degrees(math.atan(self.mu_2)):.4g}°), "
                             f"got theta = {ck._fmt(th)}°")
        return ck.out(self.I0 * (t - self.mu_s) / (self.mu_2 - t))

    def tangent(self, I_t) -> Rheology:
        """theory.Rheology of the tangent of mu(I) at I_t >= 0 (module docstring); same nu and slip."""
        i = float(ck.nonnegative("I_t", I_t))
        beta = float(self.slope(i))
        mu0 = float(self.friction(i)) - beta * i
        return Rheology(mu0=mu0, beta=beta, nu=self.nu, slip_length_d=self.slip_length_d)

    def tangent_at_theta(self, theta) -> Rheology:
        """The tangent at the steady inertial number of slope theta: exact for the steady state."""
        return self.tangent(float(self.steady_inertial_number(theta)))


def steady_com_velocity(h, d, theta, law: SaturatingLaw, g=9.81):
    """Steady v_COM,inf = A sqrt(h) (2 h / 5 + ell) [m/s], A = I_theta sqrt(nu g cos th) / d (closed form).

    Any local mu(I): I is uniform at steady state (module docstring); ell = slip_length_d d.
    h [m] > 0, d [m] > 0, theta [deg] with mu_s < tan th < mu_2, g [m/s^2] > 0.
    """
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    i_th = np.asarray(law.steady_inertial_number(theta), float)
    a = i_th * np.sqrt(law.nu * gg * np.cos(np.radians(np.asarray(theta, float)))) / dd
    return ck.out(a * np.sqrt(hh) * (0.4 * hh + law.slip_length_d * dd))


def steady_profile(y, h, d, theta, law: SaturatingLaw, g=9.81):
    """Steady v(y) = (2/3) A (h^{3/2} - y^{3/2}) + ell A sqrt(h) [m/s], y [m] in [0, h] below the surface."""
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    yy = ck.depth(y, hh)
    i_th = np.asarray(law.steady_inertial_number(theta), float)
    a = i_th * np.sqrt(law.nu * gg * np.cos(np.radians(np.asarray(theta, float)))) / dd
    return ck.out(2.0 / 3.0 * a * (hh**1.5 - yy**1.5) + law.slip_length_d * dd * a * np.sqrt(hh))
