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

Basal slip (extension, ``Rheology.slip_length_d`` > 0; not in the paper).  The rough base v(h) = 0
is replaced by the Navier condition u(base) = ell * (shear rate at the base), ell = slip_length_d * d.
In the depth coordinate y (pointing into the layer, towards the base) the shear rate at the base is
-dv/dy|_h > 0, so the condition reads

    v(h) + ell dv/dy(h) = 0        (Robin; ell = 0 is the paper's no-slip base).

The modes keep the form phi_n above (the free-surface condition selects the same solution);
with sqrt(y) phi_n' = -(9/16) (kappa_n^2 / h^{3/2}) sqrt(y) J_{2/3}(z) the Robin condition becomes
the eigenvalue equation, with lambda = ell / h,

    J_{-1/3}(kappa_n) = (3/4) lambda kappa_n J_{2/3}(kappa_n).

Its n-th root lies between the (n-1)-th zero of J_{2/3} (0 for n = 1; lambda -> inf, free slip)
and the n-th zero of J_{-1/3} (lambda = 0) and decreases with lambda (Sturm-Liouville comparison),
so T_n = C h^{3/2} / (kappa_n^2 sqrt(g) d) grows with slip.  For lambda << 1 (J_{-1/3}' = -J_{2/3}
at a zero of J_{-1/3}) kappa_n = kappa_n(0) (1 - 3 lambda/4) + O(lambda^2), so
T_n = T_n(0) (1 + 3 lambda/2);
for lambda >> 1, kappa_1^2 -> 16/(9 lambda) and T_1 -> ell sqrt(h) / D (D of rheology.diffusivity).
The operator stays self-adjoint in L2(0, h) (the boundary term sqrt(y)(u phi' - phi u') vanishes
at y = h for any two Robin functions), the modes stay orthogonal, and

    int_0^h phi_n^2 dy = (3/8) kappa_n^2 J_{2/3}(kappa_n)^2 [1 + lambda/2 + (9/16) lambda^2 kappa_n^2],
    (1/h) int_0^h phi_n dy = J_{2/3}(kappa_n) / sqrt(h)   (unchanged).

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
from scipy import optimize, special

from . import _checks as ck
from .rheology import B_coefficient, C_coefficient, Rheology, check_rheology

_NU = -1.0 / 3.0  # order of the velocity modes' Bessel function
_NU_STRESS = 2.0 / 3.0  # order of the stress modes' Bessel function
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


@lru_cache(maxsize=32)
def _stress_zeros_cached(n: int) -> tuple:
    """First n positive zeros of J_{2/3} (the free-slip, lambda -> inf, limit of the kappa_n)."""
    f = lambda z: special.jv(_NU_STRESS, z)  # noqa: E731
    out = []
    for m in range(1, n + 1):
        g = float(_mcmahon(np.array(m), _NU_STRESS))
        lo, hi = g - 1.0, g + 1.0
        if f(lo) * f(hi) > 0:  # pragma: no cover - McMahon is accurate to << 1 here
            raise RuntimeError(f"could not bracket zero {m} of J_2/3 near {g}")
        out.append(optimize.brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    z = np.array(out)
    if np.any(np.diff(z) < 2.5) or np.any(np.diff(z) > 3.8):  # zeros are ~pi apart
        raise RuntimeError("zeros of J_2/3 not simple/ordered as expected")  # pragma: no cover
    return tuple(z)


def _robin_residual(z: float, slip_ratio: float) -> float:
    """z^{1/3} [J_{-1/3}(z) - (3/4) lambda z J_{2/3}(z)]: finite at z = 0, zero at the slip kappa_n."""
    zz = np.array([z], dtype=float)
    return float(_zJ(zz)[0] - 0.75 * slip_ratio * z * np.cbrt(z) * special.jv(_NU_STRESS, z))


@lru_cache(maxsize=256)
def _kappa_slip_cached(n: int, slip_ratio: float) -> tuple:
    dirichlet = _kappa_cached(n)  # lambda = 0: zeros of J_{-1/3}
    neumann = (0.0,) + _stress_zeros_cached(n)[: n - 1]  # lambda -> inf: 0 and zeros of J_{2/3}
    out = []
    for m in range(n):
        lo, hi = neumann[m], dirichlet[m]
        f_lo, f_hi = _robin_residual(lo, slip_ratio), _robin_residual(hi, slip_ratio)
        if f_lo * f_hi > 0:
            # only when lambda is so small that the root is hi to rounding
            if abs(f_hi) <= 1e-12 * abs(f_lo):
                out.append(hi)
                continue
            raise RuntimeError(  # pragma: no cover - the interlacing brackets always hold
                f"could not bracket slip eigenvalue {m + 1} (lambda = {slip_ratio:g})")
        out.append(optimize.brentq(_robin_residual, lo, hi, args=(slip_ratio,), xtol=1e-300,
                                   rtol=4 * np.finfo(float).eps, maxiter=500))
    return tuple(out)


def kappa(n: int, slip_ratio=0.0) -> np.ndarray:
    """First ``n`` eigenvalues kappa_1 < kappa_2 < ... of the slope modes (Eq. 8, Table 1).

    slip_ratio = ell / h = 0 (default, the paper): the positive zeros of J_{-1/3}, bracketed around
    the McMahon asymptotics and refined with scipy.optimize.brentq;
    kappa(3) ~ [1.8663, 4.9911, 8.1207] (Table 1 prints 1.87, 4.99, 8.12).
    slip_ratio = lambda > 0 (Navier slip length ell over thickness h): the roots of
    J_{-1/3}(kappa) = (3/4) lambda kappa J_{2/3}(kappa), one in each interval
    [j_{2/3, n-1}, j_{-1/3, n}] (j_{2/3, 0} = 0), found by brentq on that bracket.
    """
    n = ck.n_modes("n", n)
    lam = float(ck.nonnegative("slip_ratio", slip_ratio))
    if lam == 0.0:
        return np.array(_kappa_cached(n))
    return np.array(_kappa_slip_cached(n, lam))


def _slip_ratio(rh: Rheology, h, d):
    """lambda = ell / h = slip_length_d d / h (dimensionless), broadcast over h and d."""
    return rh.slip_length_d * np.asarray(d, dtype=float) / np.asarray(h, dtype=float)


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


def _mode_values(y, h: float, k: np.ndarray) -> np.ndarray:
    """phi_n(y) = (3/4) h^{-1/2} kappa_n^{2/3} z^{1/3} J_{-1/3}(z), z = kappa_n (y/h)^{3/4} [m^{-1/2}]."""
    x34 = (y / h) ** 0.75
    z = x34[..., None] * k
    return 0.75 / math.sqrt(h) * k ** (2.0 / 3.0) * _zJ(z)


def mode_shapes(y, h, n_modes: int, slip_length=0.0) -> np.ndarray:
    """Velocity modes phi_n(y) = d/dy[sqrt(y) J_{2/3}(kappa_n (y/h)^{3/4})] [m^{-1/2}].

    Returns an array of shape y.shape + (n_modes,).  y in [0, h].  slip_length = ell [m] >= 0
    selects the kappa_n of the Robin base v + ell dv/dy = 0 (0: the paper's no-slip base).
    """
    n_modes = ck.n_modes("n_modes", n_modes)
    h = float(ck.positive("h", h))
    y = ck.depth(y, h)
    ell = float(ck.nonnegative("slip_length", slip_length))
    return _mode_values(y, h, kappa(n_modes, ell / h))


def _mode_norms(k: np.ndarray, slip_ratio: float) -> np.ndarray:
    return 0.375 * k**2 * special.jv(2.0 / 3.0, k) ** 2 * (1.0 + 0.5 * slip_ratio + 0.5625 * slip_ratio**2 * k**2)


def mode_norms(n_modes: int, slip_ratio=0.0) -> np.ndarray:
    """int_0^h phi_n^2 dy = (3/8) kappa_n^2 J_{2/3}(kappa_n)^2 [1 + lambda/2 + (9/16) lambda^2 kappa_n^2].

    Dimensionless and independent of h at fixed lambda = slip_ratio = ell / h (lambda = 0: the paper).
    """
    lam = float(ck.nonnegative("slip_ratio", slip_ratio))
    return _mode_norms(kappa(n_modes, lam), lam)


def mode_means(h, n_modes: int, slip_length=0.0) -> np.ndarray:
    """Depth averages (1/h) int_0^h phi_n dy = J_{2/3}(kappa_n) / sqrt(h) [m^{-1/2}]; slip_length = ell [m]."""
    h = float(ck.positive("h", h))
    ell = float(ck.nonnegative("slip_length", slip_length))
    return special.jv(2.0 / 3.0, kappa(n_modes, ell / h)) / math.sqrt(h)


def _kappa_n(n: int, slip_ratio) -> np.ndarray:
    """kappa_n for each element of the array slip_ratio (same shape)."""
    lam = np.asarray(slip_ratio, dtype=float)
    return np.vectorize(lambda x: kappa(n, x)[-1], otypes=[float])(lam)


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
        k = _kappa_n(n, _slip_ratio(rh, hh, dd))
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
        return _mode_values(ck.depth(y, self.h), self.h, self.kappa)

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
    phi = _mode_values(y, h, k)
    proj = (wt * 2.0 * h * w * f) @ phi
    a = proj / _mode_norms(k, lam)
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
