"""Bessel-series solution of the slope flow (Eq. 8, Table 1, Eqs. 9-11).

Momentum balance (Eqs. 3 + 6 with N = rho g cos(theta) y, rho = nu rho_p):

    dv/dt = g (sin th - mu0 cos th) + D d/dy( sqrt(y) dv/dy ),   D = beta d sqrt(g cos th / nu),

with sqrt(y) dv/dy -> 0 at the free surface y = 0 and v(h) = 0 at the rough base.
Its eigen-solutions are the velocity modes

    phi_n(y) = d/dy[ sqrt(y) J_{2/3}(z) ] = (3/4) h^{-1/2} kappa_n^{2/3} z^{1/3} J_{-1/3}(z),
    z = kappa_n (y/h)^{3/4},

which vanish at y = h iff J_{-1/3}(kappa_n) = 0 (hence kappa_n are the zeros of J_{-1/3}).
They are eigenfunctions of the self-adjoint operator (sqrt(y) phi')' and therefore orthogonal
in plain L2(0, h), with  int_0^h phi_n^2 dy = (3/8) kappa_n^2 J_{2/3}(kappa_n)^2  (dimensionless).
(Equivalently the stress modes sqrt(y) J_{2/3}(z) are orthogonal with weight y^{-1/2}, which is
the relation printed under Eq. 9.)  The series of Eq. 8 is

    v(y, t) = v_p(y) + (16/9) h^2 sum_n (b_n / kappa_n^2) phi_n(y) exp(-t/T_n),

with T_n = C h^{3/2} / (kappa_n^2 sqrt(g) d) and b_n from projecting (v0 - v_p) on phi_n.
Units: y, h, d in m; t, T_n in s; v in m/s; g in m/s^2; theta in degrees; b_n in m^{-3/2} s^{-1}.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import optimize, special

from . import _checks as ck
from .rheology import B_coefficient, C_coefficient, Rheology, check_rheology

_NU = -1.0 / 3.0
# z^{1/3} J_{-1/3}(z) = 2^{1/3}/Gamma(2/3) * sum_k (-z^2/4)^k / (k! (2/3)_k)
_F0 = 2.0 ** (1.0 / 3.0) / math.gamma(2.0 / 3.0)


def _mcmahon(m: np.ndarray, nu: float = _NU) -> np.ndarray:
    """McMahon asymptotic expansion of the m-th positive zero of J_nu (A&S 9.5.12)."""
    mu = 4.0 * nu * nu
    b = (m + nu / 2.0 - 0.25) * math.pi
    e = 8.0 * b
    return b - (mu - 1) / e - 4 * (mu - 1) * (7 * mu - 31) / (3 * e**3)


@lru_cache(maxsize=32)
def _kappa_cached(n: int) -> tuple:
    f = lambda z: special.jv(_NU, z)  # noqa: E731
    out = []
    for m in range(1, n + 1):
        g = float(_mcmahon(np.array(m)))
        lo, hi = max(g - 1.0, 1e-6), g + 1.0
        if f(lo) * f(hi) > 0:  # pragma: no cover - McMahon is accurate to << 1 here
            raise RuntimeError(f"could not bracket zero {m} of J_-1/3 near {g}")
        out.append(optimize.brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    z = np.array(out)
    if np.any(np.diff(z) < 2.5) or np.any(np.diff(z) > 3.8):  # zeros are ~pi apart
        raise RuntimeError("zeros of J_-1/3 not simple/ordered as expected")  # pragma: no cover
    return tuple(z)


def kappa(n: int) -> np.ndarray:
    """First ``n`` positive zeros kappa_1 < kappa_2 < ... of J_{-1/3} (Eq. 8, Table 1).

    Bracketed around the McMahon asymptotics and refined with scipy.optimize.brentq.
    kappa(3) ~ [1.8663, 4.9911, 8.1207] (Table 1 prints 1.87, 4.99, 8.12).
    """
    n = ck.n_modes("n", n)
    return np.array(_kappa_cached(n))


def _zJ(z):
    """z^{1/3} J_{-1/3}(z), finite at z = 0 (series below z = 0.05)."""
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    small = z < 0.05
    zs = z[small]
    q = -(zs * zs) / 4.0
    # terms: k=0..3 of q^k / (k! (2/3)_k)
    c1 = 1.0 / (2.0 / 3.0)
    c2 = c1 / (2 * (5.0 / 3.0))
    c3 = c2 / (3 * (8.0 / 3.0))
    out[small] = _F0 * (1 + q * (c1 + q * (c2 + q * c3)))
    zl = z[~small]
    out[~small] = np.cbrt(zl) * special.jv(_NU, zl)
    return out


def mode_shapes(y, h, n_modes: int) -> np.ndarray:
    """Velocity modes phi_n(y) = d/dy[sqrt(y) J_{2/3}(kappa_n (y/h)^{3/4})] [m^{-1/2}].

    Returns an array of shape y.shape + (n_modes,).  y in [0, h].
    """
    n_modes = ck.n_modes("n_modes", n_modes)
    h = float(ck.positive("h", h))
    y = ck.depth(y, h)
    k = kappa(n_modes)
    x34 = (y / h) ** 0.75
    z = x34[..., None] * k
    return 0.75 / math.sqrt(h) * k ** (2.0 / 3.0) * _zJ(z)


def mode_norms(n_modes: int) -> np.ndarray:
    """int_0^h phi_n^2 dy = (3/8) kappa_n^2 J_{2/3}(kappa_n)^2 (dimensionless, independent of h)."""
    k = kappa(n_modes)
    return 0.375 * k**2 * special.jv(2.0 / 3.0, k) ** 2


def mode_means(h, n_modes: int) -> np.ndarray:
    """Depth averages (1/h) int_0^h phi_n dy = J_{2/3}(kappa_n) / sqrt(h) [m^{-1/2}]."""
    h = float(ck.positive("h", h))
    return special.jv(2.0 / 3.0, kappa(n_modes)) / math.sqrt(h)


def acceleration_time(h, d, theta, rh: Rheology, g=9.81, n=1):
    """Eqs. 8-9: T_n = C(theta) h^{3/2} / (kappa_n^2 sqrt(g) d) [s].

    h [m] > 0 flow thickness, d [m] > 0 grain size, theta [deg] with sin th > mu0 cos th,
    g [m/s^2] > 0, n >= 1 mode index (T = T_1).
    """
    rh = check_rheology(rh)
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    ck.slope_angle(theta, rh.mu0)
    n = ck.n_modes("n", n)
    k = kappa(n)[-1]
    return ck.out(C_coefficient(theta, rh) * hh**1.5 / (k * k * np.sqrt(gg) * dd))


def steady_velocity_scale(h, d, theta, rh: Rheology, g=9.81):
    """Surface velocity of the Bagnold profile, (2/3) B sqrt(g) h^{3/2} / d [m/s] (Eq. 8)."""
    rh = check_rheology(rh)
    hh = ck.positive("h", h)
    dd = ck.positive("d", d)
    gg = ck.positive("g", g)
    return ck.out(2.0 / 3.0 * B_coefficient(theta, rh) * np.sqrt(gg) * hh**1.5 / dd)


def steady_profile(y, h, d, theta, rh: Rheology, g=9.81):
    """Eq. 8 (theta > theta_r): Bagnold profile v_p = (2/3) B sqrt(g) h^{3/2}/d [1 - (y/h)^{3/2}] [m/s].

    y [m] in [0, h] is the depth below the free surface (broadcast against h, theta, ...).
    """
    hh = ck.positive("h", h)
    vs = steady_velocity_scale(h, d, theta, rh, g)
    yy = ck.depth(y, hh)
    return ck.out(vs * (1.0 - (yy / hh) ** 1.5))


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
    b_n [m^{-3/2} s^{-1}] (the paper's coefficients), amp_n = (16/9) h^2 b_n / kappa_n^2 [m^{1/2}/s].
    """

    h: float
    v_top: float
    kappa: np.ndarray
    T: np.ndarray
    b: np.ndarray
    amp: np.ndarray

    @property
    def n_modes(self) -> int:
        return len(self.kappa)

    def modes(self, y) -> np.ndarray:
        return mode_shapes(y, self.h, self.n_modes)

    def steady(self, y):
        y = ck.depth(y, self.h)
        return self.v_top * (1.0 - (y / self.h) ** 1.5)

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
        w = self.amp * mode_means(self.h, self.n_modes)
        return 0.6 * self.v_top + np.exp(-t[..., None] / self.T) @ w


def mode_series(h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50, n_quad=None) -> ModeSeries:
    """Build the truncated series of Eq. 8 for initial profile v0(y) (None = at rest).

    The coefficients come from the L2(0, h) orthogonality of the velocity modes:
        a_n = int (v0 - v_p) phi_n dy / int phi_n^2 dy,   b_n = 9 kappa_n^2 a_n / (16 h^2),
    with Gauss-Legendre quadrature in w = (y/h)^{1/2} (integrand analytic in w).
    """
    rh = check_rheology(rh)
    n_modes = ck.n_modes("n_modes", n_modes)
    h = float(ck.positive("h", h))
    d = float(ck.positive("d", d))
    g = float(ck.positive("g", g))
    theta = float(ck.slope_angle(theta, rh.mu0))
    k = kappa(n_modes)
    T = C_coefficient(theta, rh) * h**1.5 / (k**2 * math.sqrt(g) * d)
    vtop = float(steady_velocity_scale(h, d, theta, rh, g))
    if n_quad is None:
        n_quad = 64 + 12 * n_modes
    w, wt = _gauss_w(int(n_quad))
    y = h * w * w
    f = _check_v0(v0, y) - vtop * (1.0 - w**3)
    phi = mode_shapes(y, h, n_modes)
    proj = (wt * 2.0 * h * w * f) @ phi
    a = proj / mode_norms(n_modes)
    b = 9.0 * k**2 * a / (16.0 * h * h)
    amp = 16.0 / 9.0 * h * h * b / k**2
    return ModeSeries(h=h, v_top=vtop, kappa=k, T=T, b=b, amp=amp)


def series_coefficients(h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50) -> np.ndarray:
    """The paper's b_n of Eq. 8 (first ``n_modes``) for initial profile v0(y) [m^{-3/2} s^{-1}]."""
    return mode_series(h, d, theta, rh, g, v0, n_modes).b


def velocity_profile(y, t, h, d, theta, rh: Rheology, g=9.81, v0=None, n_modes=50):
    """Eq. 8: v(y, t) [m/s] on a slope, full series truncated to ``n_modes`` terms.

    y [m] depth in [0, h]; t [s] >= 0 (y and t broadcast: pass y[:, None], t[None, :]
    for a grid; that case uses a single matrix product).  v0: callable initial
    profile v0(y) [m/s] or None (at rest).
    """
    s = mode_series(h, d, theta, rh, g, v0, n_modes)
    return ck.out(s.velocity(y, t))


def com_velocity(t, h, d, theta, rh: Rheology, g=9.81, n_modes=1):
    """Depth-averaged (COM) velocity [m/s] of a slide starting at rest.

    n_modes = 1: Eq. 11, v_COM = (2/5) B sqrt(g) h^{3/2}/d (1 - exp(-t/T)), i.e. the paper's
    one-mode approximation (Eq. 10 averaged over depth).
    n_modes > 1: exact depth average of the series of Eq. 8 with that many modes.
    """
    rh = check_rheology(rh)
    n_modes = ck.n_modes("n_modes", n_modes)
    tt = ck.nonnegative("t", t)
    if n_modes == 1:
        T = acceleration_time(h, d, theta, rh, g)
        vinf = 0.6 * steady_velocity_scale(h, d, theta, rh, g)
        return ck.out(vinf * -np.expm1(-tt / T))
    s = mode_series(h, d, theta, rh, g, None, n_modes)
    return ck.out(s.com(tt))
