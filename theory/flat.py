"""Deceleration on the flat plane with the one-mode approximation (Eqs. 16-19).

Eq. 16:  v(y, t) = v_s(y) exp(-(t - t_s)/Tbar) - mu0 g (t - t_s),   Tbar = T sqrt(cos theta),
where T is the slope's T_1 at theta (equivalently C(0) h^{3/2} / (kappa_1^2 sqrt(g) d)).
A depth locks when v reaches 0 and stays at rest (Eq. 17).  With a = v_s / (mu0 g Tbar) the
lock time has the closed form  t_f - t_s = Tbar W0(a)  (Lambert W), and the distance
travelled by that depth is  mu0 g Tbar^2 [a - W - W^2/2] = mu0 g Tbar^2 W (e^W - 1 - W/2).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import special

from . import _checks as ck
from .rheology import Rheology, require_no_slip
from .series import _gauss_w, acceleration_time
from .slope import exit_surface_velocity


def flat_transient_time(h, d, theta, rh: Rheology, g=9.81):
    """Tbar = T(theta) sqrt(cos theta) [s] (Eq. 16), the flat-plane one-mode decay time.

    Equal to C(0) h^{3/2} / (kappa_1^2 sqrt(g) d); with basal slip kappa_1 is the slip eigenvalue
    (same lambda = ell / h on the flat plane), as in acceleration_time.
    """
    T = np.asarray(acceleration_time(h, d, theta, rh, g))
    return ck.out(T * np.sqrt(np.cos(np.radians(np.asarray(theta, float)))))


def _lambertw0(a):
    w = special.lambertw(np.asarray(a, dtype=float), 0)
    return np.real(w)


def lock_delay(v_s, Tbar, mu0, g=9.81):
    """Eq. 17 solved exactly: t_f - t_s = Tbar W0(v_s / (mu0 g Tbar)) [s]; v_s [m/s] >= 0."""
    vs = ck.nonnegative("v_s", v_s)
    Tb = ck.positive("Tbar", Tbar)
    m = ck.positive("mu0", mu0)
    gg = ck.positive("g", g)
    return ck.out(Tb * _lambertw0(vs / (m * gg * Tb)))


def layer_distance(v_s, Tbar, mu0, g=9.81):
    """int_{t_s}^{t_f} v dt for one depth [m] under Eq. 16 with locking (Eq. 17)."""
    vs = ck.nonnegative("v_s", v_s)
    Tb = ck.positive("Tbar", Tbar)
    m = ck.positive("mu0", mu0)
    gg = ck.positive("g", g)
    W = _lambertw0(vs / (m * gg * Tb))
    return ck.out(m * gg * Tb**2 * W * (np.expm1(W) - 0.5 * W))


def flat_distance_profile(v_top, h, Tbar, mu0, g=9.81, n_quad=200):
    """Eq. 18 for v_s(y) = v_top [1 - (y/h)^{3/2}]: (1/h) int_0^h int v dt dy [m].

    Depth integral by Gauss-Legendre in w = (y/h)^{1/2} (integrand analytic in w).
    """
    vt = ck.nonnegative("v_top", v_top)
    ck.positive("h", h)
    w, wt = _gauss_w(int(n_quad))
    vs = vt[..., None] * (1.0 - w**3)
    Tb = np.asarray(Tbar, dtype=float)[..., None]
    return ck.out(np.sum(wt * 2.0 * w * np.asarray(layer_distance(vs, Tb, mu0, g)), axis=-1))


def flat_distance(H_com, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 18: COM distance on the flat plane Lbar_COM [m] from the one-mode exit profile.

    v_s(y) is Eq. 10 at the exit time t_s of Eq. 12; each depth follows Eq. 16 and locks at
    t_f(y) from Eq. 17 (solved with the Lambert W function); the depth integral is numerical.
    The paper's no-slip result: raises ValueError for rh.slip_length_d > 0.
    """
    rh = require_no_slip(rh, "flat_distance")
    vt = np.asarray(exit_surface_velocity(H_com, h, d, theta, rh, g))
    Tb = np.asarray(flat_transient_time(h, d, theta, rh, g))
    return flat_distance_profile(vt, h, Tb, rh.mu0, g)


def braking_distance(eps, mu0, g=9.81):
    """Eq. 19: Lbar_COM = eps_s^k / (mu0 g) [m], the upper bound for constant friction mu0.

    eps [m^2/s^2] >= 0 kinetic energy per unit mass at the slope exit.
    """
    e = ck.nonnegative("eps", eps)
    m = ck.positive("mu0", mu0)
    gg = ck.positive("g", g)
    return ck.out(e / (m * gg))
