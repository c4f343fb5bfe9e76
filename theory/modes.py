"""Eigenmodes of the slope flow (Eq. 8, Table 1): eigenvalues kappa_n, velocity modes phi_n, norms.

The operator of the slope flow (:mod:`theory.series`), d/dy( sqrt(y) d/dy ) on the depth y in [0, h]
with sqrt(y) dv/dy -> 0 at the free surface y = 0 and a rough base at y = h, has eigen-solutions:
the velocity modes

    phi_n(y) = d/dy[ sqrt(y) J_{2/3}(z) ] = (3/4) h^{-1/2} kappa_n^{2/3} z^{1/3} J_{-1/3}(z),
    z = kappa_n (y/h)^{3/4},

which vanish at y = h iff J_{-1/3}(kappa_n) = 0 (hence kappa_n are the zeros of J_{-1/3}).
They are eigenfunctions of the self-adjoint operator (sqrt(y) phi')' and therefore orthogonal
in plain L2(0, h), with  int_0^h phi_n^2 dy = (3/8) kappa_n^2 J_{2/3}(kappa_n)^2  (dimensionless).
(Equivalently the stress modes sqrt(y) J_{2/3}(z) are orthogonal with weight y^{-1/2}, which is
the relation printed under Eq. 9.)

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

Units: y, h in m; phi_n in m^{-1/2}; kappa_n, lambda and the norms dimensionless.
The eigenproblem has no rheology in it: these functions take numbers only (kappa, the slip ratio
lambda or the slip length ell [m]); theory.series turns a Rheology into them.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import optimize, special

from . import _checks as ck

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


def mode_values(y, h: float, k: np.ndarray) -> np.ndarray:
    """phi_n(y) for the eigenvalues ``k`` (y already checked against h) = (3/4) h^{-1/2} kappa_n^{2/3} z^{1/3} J_{-1/3}(z), z = kappa_n (y/h)^{3/4} [m^{-1/2}]."""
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
    return mode_values(y, h, kappa(n_modes, ell / h))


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


def kappa_n(n: int, slip_ratio) -> np.ndarray:
    """The n-th eigenvalue kappa_n for each element of the array ``slip_ratio`` = ell / h (same shape)."""
    lam = np.asarray(slip_ratio, dtype=float)
    return np.vectorize(lambda x: kappa(n, x)[-1], otypes=[float])(lam)
