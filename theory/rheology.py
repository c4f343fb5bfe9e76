"""Granular rheology: inertial number and linearised mu(I) friction (Eqs. 4-6, 9).

Units: SI throughout; angles in degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _checks as ck


@dataclass(frozen=True)
class Rheology:
    """Linearised mu(I) rheology, Eq. 5: mu = mu0 + beta * I.

    Parameters
    ----------
    mu0 : float
        Rate-independent friction coefficient (dimensionless), 0 < mu0.  Sand: 0.55.
    beta : float
        Rate-strengthening coefficient of I (dimensionless), beta > 0.  Sand: 0.5.
    nu : float
        Solid fraction rho / rho_p (dimensionless), 0 < nu < 1.  Sand: 0.55.
    slip_length_d : float
        Navier slip length at the base in grain diameters, ell = slip_length_d * d (dimensionless),
        slip_length_d >= 0.  0 (default) is the paper's rough, no-slip base.  With ell > 0 the base
        velocity obeys u(base) = ell * (shear rate at the base); see theory/modes.py.  Implemented
        by the series (Eq. 8), steady state and solve_slope; the one-mode exit/runout formulas of
        Eqs. 12-20 and the flat-plane solver are the paper's no-slip results and refuse slip > 0.
    """

    mu0: float = 0.55
    beta: float = 0.5
    nu: float = 0.55
    slip_length_d: float = 0.0

    def __post_init__(self):
        for name in ("mu0", "beta", "nu", "slip_length_d"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name} must be a real number, got {v!r}")
            if not math.isfinite(float(v)):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if not self.mu0 > 0:
            raise ValueError(f"mu0 must be > 0, got {self.mu0}")
        if not self.beta > 0:
            raise ValueError(f"beta must be > 0, got {self.beta}")
        if not 0 < self.nu < 1:
            raise ValueError(f"nu must satisfy 0 < nu < 1 (solid fraction), got {self.nu}")
        if not self.slip_length_d >= 0:
            raise ValueError(
                f"slip_length_d must be >= 0 (basal slip length in grain diameters), got {self.slip_length_d}"
            )

    @property
    def has_slip(self) -> bool:
        """True if the base slides (slip_length_d > 0)."""
        return self.slip_length_d > 0

    @property
    def repose_angle(self) -> float:
        """theta_r = atan(mu0) in degrees: the slope accelerates only for theta > theta_r."""
        return math.degrees(math.atan(self.mu0))

    def inertial_number(self, shear_rate, pressure, d, rho_p):
        """Eq. 4: I = gamma_dot d / sqrt(N / rho_p) (dimensionless).

        shear_rate [1/s] >= 0, pressure N [Pa] > 0, grain size d [m] > 0,
        grain density rho_p [kg/m^3] > 0.
        """
        gd = ck.nonnegative("shear_rate", shear_rate)
        n = ck.positive("pressure", pressure)
        dd = ck.positive("d", d)
        rp = ck.positive("rho_p", rho_p)
        return ck.out(gd * dd / np.sqrt(n / rp))

    def friction(self, I):
        """Eq. 5: mu(I) = mu0 + beta I (dimensionless), I >= 0."""
        i = ck.nonnegative("I", I)
        return ck.out(self.mu0 + self.beta * i)


def check_rheology(rh) -> Rheology:
    if not isinstance(rh, Rheology):
        raise ValueError(f"rh must be a theory.Rheology instance, got {type(rh).__name__}")
    return rh


def require_no_slip(rh: Rheology, what: str) -> Rheology:
    """Refuse basal slip in a formula that is the paper's no-slip result (ValueError naming it)."""
    rh = check_rheology(rh)
    if rh.has_slip:
        raise ValueError(
            f"{what} is the paper's no-slip result and does not support basal slip "
            f"(got slip_length_d={rh.slip_length_d:g}); use slip_length_d=0, or the slip-aware "
            "velocity_profile / com_velocity / steady_com_velocity / solve_slope"
        )
    return rh


def B_coefficient(theta, rh: Rheology):
    """Eq. 9: B(theta) = sqrt(nu) (sin theta - mu0 cos theta) / (beta sqrt(cos theta)) (dimensionless).

    Requires sin(theta) > mu0 cos(theta) (accelerating slope); theta in degrees.
    """
    rh = check_rheology(rh)
    th = np.radians(ck.slope_angle(theta, rh.mu0))
    return ck.out(math.sqrt(rh.nu) * (np.sin(th) - rh.mu0 * np.cos(th)) / (rh.beta * np.sqrt(np.cos(th))))


def C_coefficient(theta, rh: Rheology):
    """Eq. 9: C(theta) = 16 sqrt(nu) / (9 beta sqrt(cos theta)) (dimensionless); 0 <= theta < 90."""
    rh = check_rheology(rh)
    th = ck.as_float("theta", theta)
    if np.any((th < 0) | (th >= 90)):
        raise ValueError(f"theta must satisfy 0° <= theta < 90°, got {ck._fmt(th)}")
    return ck.out(16.0 * math.sqrt(rh.nu) / (9.0 * rh.beta * np.sqrt(np.cos(np.radians(th)))))


def diffusivity(d, theta, rh: Rheology, g=9.81):
    """D = beta d sqrt(g cos(theta) / nu) [m^(3/2)/s], from Eqs. 3 + 6.

    The momentum balance becomes dv/dt = g (sin th - mu0 cos th) + D d/dy( sqrt(y) dv/dy ).
    """
    rh = check_rheology(rh)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    th = ck.as_float("theta", theta)
    if np.any((th < 0) | (th >= 90)):
        raise ValueError(f"theta must satisfy 0° <= theta < 90°, got {ck._fmt(th)}")
    return ck.out(rh.beta * dd * np.sqrt(gg * np.cos(np.radians(th)) / rh.nu))
