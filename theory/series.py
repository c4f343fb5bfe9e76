"""Bessel-series solution of the slope flow (Eq. 8, Table 1, Eqs. 9-11).

Momentum balance (Eqs. 3 + 6 with N = rho g cos(theta) y, rho = nu rho_p):

    dv/dt = g (sin th - mu0 cos th) + D d/dy( sqrt(y) dv/dy ),   D = beta d sqrt(g cos th / nu),

with sqrt(y) dv/dy -> 0 at the free surface y = 0 and v(h) = 0 at the rough base (with basal slip,
an extension: the Robin base v(h) + ell dv/dy(h) = 0).  Its eigen-solutions, the velocity modes
phi_n(y) and their eigenvalues kappa_n (the zeros of J_{-1/3}; with slip the Robin roots), orthogonal
in L2(0, h), are :mod:`theory.modes`.  The series of Eq. 8 is

    v(y, t) = v_p(y) + (16/9) h^2 sum_n (b_n / kappa_n^2) phi_n(y) exp(-t/T_n),

with T_n = C h^{3/2} / (kappa_n^2 sqrt(g) d) and b_n from projecting (v0 - v_p) on phi_n.

Basal slip (extension, ``Rheology.slip_length_d`` > 0; not in the paper): the kappa_n decrease with
lambda = ell / h (theory.modes), so T_n grows: T_n = T_n(0) (1 + 3 lambda/2) for lambda << 1,
and T_1 -> ell sqrt(h) / D for lambda >> 1 (D of rheology.diffusivity).
The steady profile adds the uniform slip velocity u_slip = ell * B sqrt(g) h^{1/2} / d = slip_length_d
* B sqrt(g h) (ell times the steady basal shear rate B sqrt(g h) / d):  v_p = v_top [1 - (y/h)^{3/2}]
+ u_slip.  Hence u_slip / v_top = (3/2) lambda and v_COM,inf = v_top (3/5 + (3/2) lambda), so the
slip share u_slip / v_COM,inf = 5 lambda / (2 + 5 lambda) grows as the layer gets thinner.
Units: y, h, d in m; t, T_n in s; v in m/s; g in m/s^2; theta in degrees; b_n in m^{-3/2} s^{-1}.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import special

from . import _checks as ck
from .modes import kappa, kappa_n, mode_norms, mode_values
from .rheology import B_coefficient, C_coefficient, Rheology, check_rheology


def _slip_ratio(rh: Rheology, h, d):
    """lambda = ell / h = slip_length_d d / h (dimensionless), broadcast over h and d."""
    return rh.slip_length_d * np.asarray(d, dtype=float) / np.asarray(h, dtype=float)


def acceleration_time(h, d, theta, rh: Rheology, g=9.81, n=1):
    """Eqs. 8-9: T_n = C(theta) h^{3/2} / (kappa_n^2 sqrt(g) d) [s].

    h [m] > 0 flow thickness, d [m] > 0 grain size, theta [deg] with sin th > mu0 cos th,
    g [m/s^2] > 0, n >= 1 mode index (T = T_1).
    With basal slip (rh.slip_length_d > 0) kappa_n is the root of the Robin eigenvalue equation
    for lambda = slip_length_d d / h (see the module docstring): kappa_n decreases with lambda, so
    T_n grows: T_n = T_n(no slip) (1 + 3 lambda/2 + O(lambda^2)) for lambda << 1, and T_1 -> ell sqrt(h) / D
    for lambda >> 1 (D = beta d sqrt(g cos th / nu)), i.e. T_1 / T_1(no slip) ~ (9 kappa_1(0)^2 / 16) lambda.
    """
    rh = check_rheology(rh)
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    ck.slope_angle(theta, rh.mu0)
    n = ck.n_modes("n", n)
    if rh.has_slip:
        k = kappa_n(n, _slip_ratio(rh, hh, dd))
    else:
        k = kappa(n)[-1]
    return ck.out(C_coefficient(theta, rh) * hh**1.5 / (k * k * np.sqrt(gg) * dd))


def steady_velocity_scale(h, d, theta, rh: Rheology, g=9.81):
    """Surface velocity of the Bagnold profile, (2/3) B sqrt(g) h^{3/2} / d [m/s] (Eq. 8).

    This is the sheared part of the steady flow only: with basal slip the steady surface velocity
    is this plus basal_slip_velocity.
    """
    rh = check_rheology(rh)
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    return ck.out(2.0 / 3.0 * B_coefficient(theta, rh) * np.sqrt(gg) * hh**1.5 / dd)


def basal_slip_velocity(h, d, theta, rh: Rheology, g=9.81):
    """Steady basal slip u(h) = ell * gamma_dot_base = slip_length_d * B sqrt(g h) [m/s] (0 without slip).

    gamma_dot_base = B sqrt(g) h^{1/2} / d [1/s] is the steady shear rate at the base (Eq. 8
    profile differentiated) and ell = slip_length_d * d [m]; h [m], d [m], theta [deg], g [m/s^2].
    u_slip / v_COM,inf = 5 lambda / (2 + 5 lambda) with lambda = ell / h.
    """
    rh = check_rheology(rh)
    hh = ck.positive("h", h)
    ck.positive("d", d)
    gg = ck.positive("g", g)
    return ck.out(rh.slip_length_d * B_coefficient(theta, rh) * np.sqrt(gg * hh))


def steady_profile(y, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 8 (theta > theta_r): steady profile v_p(y) [m/s].

    No slip (the paper): Bagnold v_p = (2/3) B sqrt(g) h^{3/2}/d [1 - (y/h)^{3/2}].
    With basal slip: the same plus the uniform basal_slip_velocity slip_length_d B sqrt(g h).
    y [m] in [0, h] is the depth below the free surface (broadcast against h, theta, ...).
    """
    hh = ck.positive("h", h)
    vs = steady_velocity_scale(h, d, theta, rh, g)
    u_slip = basal_slip_velocity(h, d, theta, rh, g)
    yy = ck.depth(y, hh)
    return ck.out(vs * (1.0 - (yy / hh) ** 1.5) + u_slip)


def steady_com_velocity(h, d, theta, rh: Rheology, g=9.81):
    """Steady depth-averaged velocity v_COM,inf = (2/5) B sqrt(g) h^{3/2}/d + slip_length_d B sqrt(g h) [m/s].

    The first term is the t -> inf limit of Eq. 11 (the paper, no slip: (3/5) of the Bagnold
    surface velocity); the second is basal_slip_velocity (0 without slip).
    h [m] > 0, d [m] > 0, theta [deg] with sin th > mu0 cos th, g [m/s^2] > 0.
    """
    return ck.out(0.6 * np.asarray(steady_velocity_scale(h, d, theta, rh, g))
                  + np.asarray(basal_slip_velocity(h, d, theta, rh, g)))


@lru_cache(maxsize=16)
def _gauss_w(m: int):
    """Gauss-Legendre nodes/weights on w in [0, 1] (y = h w^2 removes the y^{1/2} singularities)."""
    x, wt = special.roots_legendre(m)
    w, wt = 0.5 * (x + 1.0), 0.5 * wt
    w.flags.writeable = False
    wt.flags.writeable = False
    return w, wt


def _check_v0(v0, y):
    if v0 is None:
        return np.zeros_like(y)
    if not callable(v0):
        raise ValueError(f"v0 must be a callable v0(y) [m/s] of depth y [m] or None, got {type(v0).__name__}")
    val = np.asarray(v0(y), dtype=float)
    val = np.broadcast_to(val, y.shape)
    if not np.all(np.isfinite(val)):
        raise ValueError("v0(y) must return finite velocities on [0, h]")
    return val


@dataclass(frozen=True)
class ModeSeries:
    """Truncated Eq. 8 for one set of parameters: evaluate with ``velocity(y, t)``.

    Attributes: h [m], v_top = (2/3) B sqrt(g) h^{3/2}/d [m/s], kappa_n, T_n [s],
    b_n [m^{-3/2} s^{-1}] (the paper's coefficients), amp_n = (16/9) h^2 b_n / kappa_n^2 [m^{1/2}/s],
    v_slip = steady basal slip velocity [m/s] (0 for the paper's no-slip base; with basal slip the
    kappa_n are the slip eigenvalues of the module docstring).
    """

    h: float
    v_top: float
    kappa: np.ndarray
    T: np.ndarray
    b: np.ndarray
    amp: np.ndarray
    v_slip: float = 0.0

    @property
    def n_modes(self) -> int:
        return len(self.kappa)

    def modes(self, y) -> np.ndarray:
        """phi_n(y) [m^{-1/2}] for this series' kappa_n, shape y.shape + (n_modes,)."""
        return mode_values(ck.depth(y, self.h), self.h, self.kappa)

    def steady(self, y):
        """Steady profile v_p(y) [m/s], including the basal slip velocity."""
        y = ck.depth(y, self.h)
        return self.v_top * (1.0 - (y / self.h) ** 1.5) + self.v_slip

    def grid(self, y, t) -> np.ndarray:
        """v on the outer grid y (ny,) x t (nt,) -> (ny, nt), via modes[y, n] @ exp(-t/T_n)[n, t]."""
        y = ck.depth(np.ravel(y), self.h)
        t = ck.nonnegative("t", np.ravel(t))
        m = self.modes(y) * self.amp  # (ny, n)
        e = np.exp(-t[None, :] / self.T[:, None])  # (n, nt)
        return m @ e + self.steady(y)[:, None]

    def velocity(self, y, t) -> np.ndarray:
        """v(y, t) with numpy broadcasting between y and t (chunked, no big temporaries)."""
        y = ck.depth(y, self.h)
        t = ck.nonnegative("t", t)
        if y.ndim == 2 and y.shape[1] == 1 and (t.ndim == 1 or (t.ndim == 2 and t.shape[0] == 1)):
            return self.grid(y[:, 0], t.ravel())
        yb, tb = np.broadcast_arrays(y, t)
        shape = yb.shape
        yf, tf = yb.ravel(), tb.ravel()
        out = np.empty(yf.size)
        step = 20000
        for i in range(0, yf.size, step):
            ys, ts = yf[i:i + step], tf[i:i + step]
            m = self.modes(ys) * self.amp
            out[i:i + step] = np.einsum("pn,pn->p", m, np.exp(-ts[:, None] / self.T[None, :]))
            out[i:i + step] += self.steady(ys)
        return out.reshape(shape)

    def com(self, t) -> np.ndarray:
        """Depth-averaged velocity (1/h) int_0^h v dy [m/s] using exact mode means."""
        t = ck.nonnegative("t", t)
        w = self.amp * (special.jv(2.0 / 3.0, self.kappa) / math.sqrt(self.h))  # amp_n * depth mean of phi_n
        return 0.6 * self.v_top + self.v_slip + np.exp(-t[..., None] / self.T) @ w


def mode_series(h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50, n_quad=None) -> ModeSeries:
    """Build the truncated series of Eq. 8 for initial profile v0(y) (None = at rest).

    The coefficients come from the L2(0, h) orthogonality of the velocity modes:
        a_n = int (v0 - v_p) phi_n dy / int phi_n^2 dy,   b_n = 9 kappa_n^2 a_n / (16 h^2),
    with Gauss-Legendre quadrature in w = (y/h)^{1/2} (integrand analytic in w).
    With basal slip (rh.slip_length_d > 0) kappa_n, the norms and v_p are those of the Robin base
    (module docstring); from rest a_n = -(16/9) B sqrt(g) h^2 J_{2/3}(kappa_n) / (d kappa_n^2 N_n),
    N_n = int phi_n^2 dy, with or without slip.
    """
    rh = check_rheology(rh)
    n_modes = ck.n_modes("n_modes", n_modes)
    h = float(ck.positive("h", h))
    d = float(ck.positive("d", d))
    g = float(ck.positive("g", g))
    theta = float(ck.slope_angle(theta, rh.mu0))
    lam = float(_slip_ratio(rh, h, d))
    k = kappa(n_modes, lam)
    T = C_coefficient(theta, rh) * h**1.5 / (k**2 * math.sqrt(g) * d)
    vtop = float(steady_velocity_scale(h, d, theta, rh, g))
    v_slip = float(basal_slip_velocity(h, d, theta, rh, g))
    if n_quad is None:
        n_quad = 64 + 12 * n_modes
    w, wt = _gauss_w(int(n_quad))
    y = h * w * w
    f = _check_v0(v0, y) - (vtop * (1.0 - w**3) + v_slip)
    phi = mode_values(y, h, k)
    proj = (wt * 2.0 * h * w * f) @ phi
    a = proj / mode_norms(n_modes, lam)  # the norms of these k (cached)
    b = 9.0 * k**2 * a / (16.0 * h * h)
    amp = 16.0 / 9.0 * h * h * b / k**2
    return ModeSeries(h=h, v_top=vtop, kappa=k, T=T, b=b, amp=amp, v_slip=v_slip)


def series_coefficients(h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50) -> np.ndarray:
    """The paper's b_n of Eq. 8 (first ``n_modes``) for initial profile v0(y) [m^{-3/2} s^{-1}].

    With basal slip, the b_n of the slip modes (same definition b_n = 9 kappa_n^2 a_n / (16 h^2)).
    """
    return mode_series(h, d, theta, rh, g, v0, n_modes).b


def velocity_profile(y, t, h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50):
    """Eq. 8: v(y, t) [m/s] on a slope, full series truncated to ``n_modes`` terms.

    y [m] depth in [0, h]; t [s] >= 0 (y and t broadcast: pass y[:, None], t[None, :]
    for a grid; that case uses a single matrix product).  v0: callable initial
    profile v0(y) [m/s] or None (at rest).  Honours basal slip (rh.slip_length_d > 0): the base
    then moves, v(h, t) -> basal_slip_velocity.  A v0 that breaks the Navier condition at the
    base is still expanded in L2, but converges slowly in the last few grains.
    """
    s = mode_series(h, d, theta, rh, g, v0, n_modes)
    return ck.out(s.velocity(y, t))


def com_velocity(t, h, d, theta, rh: Rheology, g=9.81, n_modes=1):
    """Depth-averaged (COM) velocity [m/s] of a slide starting at rest.

    n_modes = 1: Eq. 11, v_COM = (2/5) B sqrt(g) h^{3/2}/d (1 - exp(-t/T)), i.e. the paper's
    one-mode approximation (Eq. 10 averaged over depth).  With basal slip the one-mode form is
    v_COM = steady_com_velocity (1 - exp(-t/T_1)) with the slip T_1 of acceleration_time.
    n_modes > 1: exact depth average of the series of Eq. 8 with that many modes (slip-aware).
    """
    rh = check_rheology(rh)
    n_modes = ck.n_modes("n_modes", n_modes)
    tt = ck.nonnegative("t", t)
    if n_modes == 1:
        T = acceleration_time(h, d, theta, rh, g)
        vinf = steady_com_velocity(h, d, theta, rh, g)
        return ck.out(vinf * -np.expm1(-tt / T))
    s = mode_series(h, d, theta, rh, g, None, n_modes)
    return ck.out(s.com(tt))
