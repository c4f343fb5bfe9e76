"""COM runout, spreading and total runout (Eqs. 20-25).

Lengths in m, volumes in m^3, angles in degrees.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import _checks as ck
from .flat import flat_distance
from .modes import kappa
from .rheology import Rheology, require_no_slip
from .slope import threshold_thickness


def eq20_prefactor() -> float:
    """The 0.98 of Eq. 20: 9 kappa_1^2 / 32 = 0.9797...

    Derivation: with Eq. 19, Lbar = eps/(mu0 g).  Eq. 14 gives eps = (kappa_1^2/2)(B/C) g H/sin th
    and B/C = (9/16)(sin th - mu0 cos th), so Lbar = (9 kappa_1^2/32) (H/tan th)(tan th/mu0 - 1).
    Eq. 13 equals Eq. 14 times (h/h_thr)^3 (Eq. 15), which gives the h << h_thr branch.
    """
    return 9.0 * kappa(1)[0] ** 2 / 32.0


def eq25_prefactor() -> float:
    """The 1.25 of Eq. 25: 3 kappa_1 / (2 sqrt 5) = 1.2520...

    Eq. 11 at t_s << T: v_COM = (2/5) v_inf t_s / T with (Eq. 12) t_s^2 = 5 T H/(v_inf sin th),
    v_inf = B sqrt(g) h^{3/2}/d, v_inf/T = kappa_1^2 g B/C, B/(C sin th) = (9/16)(1 - mu0/tan th).
    """
    return 3.0 * kappa(1)[0] / (2.0 * math.sqrt(5.0))


class ComRunout(NamedTuple):
    """L_com [m] horizontal COM runout and heim_ratio = H_com / L_com (dimensionless)."""

    L_com: float
    heim_ratio: float


class Runout(NamedTuple):
    """Eq. 24: total runout L [m], Heim's ratio H/L and spreading length R_f [m] (Eq. 22)."""

    L: float
    heim_ratio: float
    R_f: float


def com_runout(H_com, h, d, theta, rh: Rheology, g=9.81) -> ComRunout:
    """L_COM = H_com / tan(theta) + Lbar_COM (Eq. 18) and H_com / L_COM (Eqs. 20-21); no basal slip."""
    rh = require_no_slip(rh, "com_runout")
    H = ck.positive("H_com", H_com)
    Lbar = np.asarray(flat_distance(H_com, h, d, theta, rh, g))
    L = H / np.tan(np.radians(np.asarray(theta, float))) + Lbar
    return ComRunout(ck.out(L), ck.out(H / L))


def com_runout_limit(H_com, h, d, theta, rh: Rheology):
    """Eq. 20 evaluated as printed, with the exact 9 kappa_1^2/32 for 0.98 [m].

    h << h_thr: H/tan th [1 + c (tan th/mu0 - 1) h^3/h_thr^3];  h >> h_thr: H/tan th [1 + c (tan th/mu0 - 1)].
    The branch is min(1, (h/h_thr)^3), i.e. the smaller of the two limiting energies (Eqs. 13, 14).
    No basal slip.
    """
    rh = require_no_slip(rh, "com_runout_limit")
    H = ck.positive("H_com", H_com)
    hh = ck.positive("h", h)
    hthr = np.asarray(threshold_thickness(H_com, d, theta, rh))
    t = np.tan(np.radians(np.asarray(theta, float)))
    r = np.minimum(1.0, (hh / hthr) ** 3)
    return ck.out(H / t * (1.0 + eq20_prefactor() * (t / rh.mu0 - 1.0) * r))


def spread_length(V, alpha_thr=1.5):
    """Eq. 22: R_f = (3 V / (pi tan alpha_thr))^{1/3} [m]; V [m^3] > 0, 0 < alpha_thr < 90 deg."""
    VV = ck.positive("V", V)
    a = ck.angle("alpha_thr", alpha_thr)
    return ck.out(np.cbrt(3.0 * VV / (math.pi * np.tan(np.radians(a)))))


def runout(H, V, mu0=0.55, alpha_thr=1.5) -> Runout:
    """Eq. 24: L = H / mu0 + R_f(V), with Heim's ratio H/L and R_f from Eq. 22.

    H [m] > 0 total drop height, V [m^3] > 0 volume, mu0 > 0, alpha_thr [deg] deposit foot angle.
    """
    HH = ck.positive("H", H)
    m = ck.positive("mu0", mu0)
    R = np.asarray(spread_length(V, alpha_thr))
    L = HH / m + R
    return Runout(ck.out(L), ck.out(HH / L), ck.out(R))


def eq25_plug_prefactor() -> float:
    """sqrt(2) = 1.4142...: the prefactor of Eq. 25 from the short-time limit of the full series.

    For t << T the full series of Eq. 8 starts as a plug: apart from a basal shear layer of
    relative thickness O(sqrt(t/T)) every depth accelerates freely at a = g (sin th - mu0 cos th),
    so v_COM = a t (1 + O(sqrt(t/T))) and the COM has travelled x = a t^2 / 2.  Setting
    x(t_s) = H_com / sin th gives t_s^2 = 2 H_com / (a sin th) and
    v_COM^s = a t_s = sqrt(2 a H_com / sin th) = sqrt(2) sqrt((1 - mu0/tan th) g H_com).
    The one-mode Eq. 11 instead starts with acceleration v_inf / T = (9 kappa_1^2 / 40) a
    = 0.784 a (same steps, see eq25_prefactor), hence 3 kappa_1/(2 sqrt 5) = sqrt(2 * 9 kappa_1^2/40).
    """
    return math.sqrt(2.0)


_EQ25_PREFACTORS = {"one_mode": eq25_prefactor, "plug": eq25_plug_prefactor}


def max_com_velocity(H_com, theta, mu0=0.55, g=9.81, approximation="one_mode"):
    """Eq. 25: v_COM^s = c sqrt((1 - mu0/tan th) g H_com) [m/s], COM velocity at the slope exit for t_s << T.

    approximation = "one_mode" (default, the paper): c = 3 kappa_1 / (2 sqrt 5) = 1.2520 (rounded to
    1.25 in the paper), from the one-mode Eq. 11 whose initial acceleration is (9 kappa_1^2/40) a;
    see eq25_prefactor.
    approximation = "plug": c = sqrt(2) = 1.4142, the t_s << T limit of the full series (and of the
    solver), where the layer accelerates as a plug at a = g (sin th - mu0 cos th); see
    eq25_plug_prefactor.  The one-mode value is 11.5 % lower.
    Neither depends on the basal condition (slip only matters once the shear layer has grown).
    H_com [m] > 0 COM drop, theta [deg] with tan(theta) > mu0, g [m/s^2] > 0.
    """
    if approximation not in _EQ25_PREFACTORS:
        raise ValueError(f"approximation must be one of {sorted(_EQ25_PREFACTORS)}, got {approximation!r}")
    H = ck.positive("H_com", H_com)
    m = float(ck.positive("mu0", mu0))
    gg = ck.positive("g", g)
    th = np.radians(ck.slope_angle(theta, m))
    return ck.out(_EQ25_PREFACTORS[approximation]() * np.sqrt((1.0 - m / np.tan(th)) * gg * H))
