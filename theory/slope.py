"""Flow down the slope with the one-mode approximation (Eqs. 10-15).

All functions take H_com [m] (drop of the centre of mass), h [m] thickness, d [m] grain
size, theta [deg], rh (Rheology) and g [m/s^2]; slope length available to the COM is
H_com / sin(theta).  These are the paper's no-slip formulas: they raise ValueError for a
Rheology with basal slip (slip_length_d > 0).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from . import _checks as ck
from .modes import kappa
from .rheology import B_coefficient, C_coefficient, Rheology, require_no_slip
from .series import acceleration_time, steady_velocity_scale


def _excess(u):
    """u - (1 - exp(-u)) evaluated without cancellation for small u (= u^2/2 - u^3/6 + ...)."""
    u = np.asarray(u, dtype=float)
    out = np.empty_like(u)
    s = np.abs(u) < 0.05
    us = u[s]
    # Taylor: sum_{k>=2} (-1)^k u^k / k!
    term = us * us / 2.0
    acc = term.copy()
    for k in range(3, 12):
        term = -term * us / k
        acc += term
    out[s] = acc
    ul = u[~s]
    out[~s] = ul + np.expm1(-ul)
    return out


def _common(H_com, h, d, theta, rh, g, what):
    rh = require_no_slip(rh, what)
    H = ck.positive("H_com", H_com)
    hh = ck.positive("h", h)
    ck.positive("d", d)
    ck.positive("g", g)
    th = ck.slope_angle(theta, rh.mu0)
    T = np.asarray(acceleration_time(h, d, theta, rh, g))
    vcom = 0.6 * np.asarray(steady_velocity_scale(h, d, theta, rh, g))  # (2/5) B sqrt(g) h^1.5/d
    L = H / np.sin(np.radians(th))
    return rh, H, hh, th, T, vcom, L


def slope_exit_time(H_com, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 12: time t_s [s] at which the COM has travelled H_com / sin(theta).

    Solves H_com/sin th = (2/5) B sqrt(g) h^{3/2}/d [t_s - T (1 - exp(-t_s/T))]
    by bracketed root finding (brentq on u = t_s/T in [sqrt(2a), 1 + a], a = L/(v_COM,inf T)).
    """
    rh, H, hh, th, T, vcom, L = _common(H_com, h, d, theta, rh, g, "slope_exit_time")
    a = np.asarray(L / (vcom * T), dtype=float)

    def one(ai):
        lo = 0.0
        hi = 1.0 + ai + math.sqrt(2.0 * ai)  # excess(hi) >= ai for all ai > 0
        f = lambda u: float(_excess(np.array(u))) - ai  # noqa: E731
        return optimize.brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)

    u = np.vectorize(one, otypes=[float])(a)
    return ck.out(u * T)


def slope_exit_time_short(H_com, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 12 for t_s << T: H_com/sin th ~ (1/5) B sqrt(g) h^{3/2} t_s^2 / (d T) = (kappa_1^2/5) g (B/C) t_s^2."""
    rh, H, hh, th, T, vcom, L = _common(H_com, h, d, theta, rh, g, "slope_exit_time_short")
    k1 = kappa(1)[0]
    BC = np.asarray(B_coefficient(theta, rh)) / np.asarray(C_coefficient(theta, rh))
    return ck.out(np.sqrt(5.0 * L / (k1**2 * np.asarray(g, float) * BC)))


def slope_exit_time_steady(H_com, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 12 for t_s >> T: t_s ~ T + H_com / (sin th v_COM,inf), v_COM,inf = (2/5) B sqrt(g) h^{3/2}/d."""
    rh, H, hh, th, T, vcom, L = _common(H_com, h, d, theta, rh, g, "slope_exit_time_steady")
    return ck.out(T + L / vcom)


def exit_velocity_profile(y, H_com, h, d, theta, rh: Rheology, g=9.81):
    """v_s(y) = v(y, t_s) from the one-mode profile, Eq. 10 at t = t_s [m/s]; y [m] in [0, h]."""
    rh, H, hh, th, T, vcom, L = _common(H_com, h, d, theta, rh, g, "exit_velocity_profile")
    ts = np.asarray(slope_exit_time(H_com, h, d, theta, rh, g))
    yy = ck.depth(y, hh)
    vtop = np.asarray(steady_velocity_scale(h, d, theta, rh, g)) * -np.expm1(-ts / T)
    return ck.out(vtop * (1.0 - (yy / hh) ** 1.5))


def exit_surface_velocity(H_com, h, d, theta, rh: Rheology, g=9.81):
    """Surface (y = 0) velocity of the one-mode exit profile, (2/3) B sqrt(g) h^{3/2}/d (1 - e^{-t_s/T}) [m/s]."""
    rh, H, hh, th, T, vcom, L = _common(H_com, h, d, theta, rh, g, "exit_surface_velocity")
    ts = np.asarray(slope_exit_time(H_com, h, d, theta, rh, g))
    return ck.out(np.asarray(steady_velocity_scale(h, d, theta, rh, g)) * -np.expm1(-ts / T))


def exit_kinetic_energy(H_com, h, d, theta, rh: Rheology, g=9.81):
    """eps_s^k = (1/2h) int_0^h v^2(y, t_s) dy [J/kg = m^2/s^2] from Eq. 10 at t_s (Eq. 12).

    With v_s = v_top [1 - (y/h)^{3/2}], int_0^1 (1 - x^{3/2})^2 dx = 9/20, so eps = (9/40) v_top^2.
    """
    vt = np.asarray(exit_surface_velocity(H_com, h, d, theta, rh, g))
    return ck.out(9.0 / 40.0 * vt**2)


def exit_kinetic_energy_steady(h, d, theta, rh: Rheology, g=9.81):
    """Eq. 13 (t_s >> T): eps = B^2 g h^3 / (10 d^2) [m^2/s^2]."""
    rh = require_no_slip(rh, "exit_kinetic_energy_steady")
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    B = np.asarray(B_coefficient(theta, rh))
    return ck.out(B**2 * gg * hh**3 / (10.0 * dd**2))


def exit_kinetic_energy_short(H_com, theta, rh: Rheology, g=9.81):
    """Eq. 14 (t_s << T): eps = (kappa_1^2 / 2) (B/C) g H_com / sin(theta) [m^2/s^2] (independent of h, d)."""
    rh = require_no_slip(rh, "exit_kinetic_energy_short")
    H = ck.positive("H_com", H_com)
    gg = ck.positive("g", g)
    th = ck.slope_angle(theta, rh.mu0)
    k1 = kappa(1)[0]
    BC = np.asarray(B_coefficient(theta, rh)) / np.asarray(C_coefficient(theta, rh))
    return ck.out(0.5 * k1**2 * BC * gg * H / np.sin(np.radians(th)))


def threshold_thickness(H_com, d, theta, rh: Rheology):
    """Eq. 15: h_thr = [45 kappa_1^2 beta^2 H_com d^2 / (16 nu (sin th - mu0 cos th) tan th)]^{1/3} [m].

    This is exactly the paper's formula.  It is the thickness at which the two limiting exit
    energies (Eqs. 13 and 14) coincide, equivalently where the t_s << T form of Eq. 12 gives
    t_s = T.  The exact Eq. 12 gives t_s = T at h = (e/2)^{1/3} h_thr ~ 1.107 h_thr; at
    h = h_thr itself t_s ~ 1.20 T.
    """
    rh = require_no_slip(rh, "threshold_thickness")
    H = ck.positive("H_com", H_com)
    dd = ck.positive("d", d)
    th = np.radians(ck.slope_angle(theta, rh.mu0))
    k1 = kappa(1)[0]
    num = 45.0 * k1**2 * rh.beta**2 * H * dd**2
    den = 16.0 * rh.nu * (np.sin(th) - rh.mu0 * np.cos(th)) * np.tan(th)
    return ck.out(np.cbrt(num / den))
