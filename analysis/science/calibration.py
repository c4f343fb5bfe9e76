"""Calibration of the theory from steady DEM flows on the slope: mu(I) (Eqs. 3-5), the flowing
solid fraction, and a Navier basal slip law.

For each steady case (one angle theta, one thickness h, one seed):

1. *Steady window.*  The profile snapshots used are those after the time ``t_start`` from
   which v_COM stays within ``tol`` (relative) of its final value (the mean of v_COM over the
   last ``final_window_s``); at least ``min_snapshots`` snapshots are kept.  When the
   profiles file says it already holds the average over the final steady window (attribute
   ``profiles_average = "window"``, see ``profiles_averaging``), every row is used as is.
   v_COM of the case is its mean over t >= t_start, with a block standard error (5 blocks).
2. *Stresses* from the depth-integrated weight (Eq. 3 with dv/dt = 0):
   N(y) = g cos(theta) int_{top}^y rho dy',  tau(y) = g sin(theta) int_{top}^y rho dy',
   rho = nu rho_p from the measured solid fraction (area fraction of unit-depth disks, so N
   and tau are per unit depth and consistent).  The integral starts above the free surface
   (where nu = 0), so dilation of the flowing layer is accounted for.  Hence mu = tau/N =
   tan(theta) at every depth: the information is in how I varies with theta and depth.
3. *Shear rate* gamma_dot = -dv/dy by a local least-squares line through ``window`` bins
   centred on each bin (a smoothed derivative).
4. *Inertial number* I = gamma_dot d / sqrt(N / rho_p) (Eq. 4).
5. *Bulk*: bins deeper than ``n_top`` grain diameters below the flowing free surface and
   higher than ``n_base`` diameters above the base (y = h, the settled thickness below the
   settled surface: the base does not move).  Excluded because (top) N -> 0 there, so
   I is dominated by noise and the dilute surface layer is not a dense flow obeying a local
   rheology; (base) the rough base orders the first grain layers, the DEM slips there and
   shears more than the bulk, and the derivative window would straddle the boundary.  With
   the default 5-bin derivative window, 3 d on each side keeps every window inside the
   material.  The flowing free surface is where the time-averaged nu crosses half its bulk value.
6. *Base.*  First grain layer: u_first = v of the lowest bin whose nu is at least half the
   bulk nu (the lowest flowing bin); local basal shear rate gamma_base = -dv/dy of a
   least-squares line through the flowing bins within ``n_base`` d of the base;
   ell_local = u_first / gamma_base.  Apparent slip (``measure_slip``): the bulk profile is
   fitted (linear least squares) with the theory's steady shape on the flowing thickness,
   v = A [1 - (y'/h_flow)^{3/2}] + u_app, y' = y - (h - h_flow) the depth below the theory's
   surface; u_app is the velocity the bulk extrapolates to at the base, and 3 A / (2 h_flow)
   its basal shear rate.  u_app - u_first is the extra shear of the basal layer (the DEM's
   lowest grains shear more than the bulk law says).

Flowing thickness: h_flow = (mass per unit width)/(rho_p nu_flow) = h nu_settled / nu_flow with
nu_flow the calibrated bulk solid fraction (``analysis.science.models.flowing_thickness``);
the theory always gets (h_flow, nu_flow) together.

Ensembles: cases are grouped over seeds (``analysis.science.ensemble``).  One point per group
(theta, h) enters the fits: the mean over seeds, with sigma = max(sem over seeds,
sqrt(sum sigma_t^2)/n) (sigma_t the time standard error of one seed's value over its steady
snapshots; the larger of the two, so that two seeds that agree by chance do not get a tiny error).

Fit of Eq. 5: the noise is in I (mu is set by the angle), so the model is fitted as
I = (mu - mu0) / beta by weighted least squares (scipy.optimize.curve_fit, absolute sigma);
the covariance of (mu0, beta) is inflated by chi^2/dof when that exceeds 1 (scatter larger than
the noise, e.g. thickness effects that a local law does not have).  nu_flow = mean of the group
bulk nu; its error the larger of the scatter between groups and the propagated noise; it is
taken as uncorrelated with (mu0, beta).

Slip law (the theory's Navier base, ``theory.Rheology(slip_length_d=...)``): the theory's steady
slip velocity is u = ell gamma_th, gamma_th = B(theta) sqrt(g h_flow) / d the theory's steady
basal shear rate, i.e. u = s B sqrt(g h_flow) with s = ell / d.  s is fitted to the measured
slip velocities of all groups by weighted least squares, s = sum(u x / sigma^2) / sum(x^2/sigma^2),
x = B sqrt(g h_flow); var(s) = 1 / sum(x^2/sigma^2), inflated by chi^2/dof when > 1.  x depends on
(mu0, beta, nu), so the covariance of (mu0, beta, nu, s) is the block matrix
[[C, C J^T], [J C, var(s) + J C J^T]] with J = ds/d(mu0, beta, nu) (finite differences).
``slip_velocity = "apparent"`` (default) fits u_app: with it the theory's bulk profile and v_COM
match the DEM's; ``"first_layer"`` fits u_first (reported as the third model,
``slip_first_layer``): it misses the extra shear of the basal layer.  A fitted s < 0 (DEM slower
than the no-slip theory) is clipped to 0 and said so.
Whether one ell describes every flow: chi^2 of the per-group s_g = u_g / x_g about the fitted
constant (p-value), and the weighted slopes of s_g against theta and against h_d (when the
steady flows span more than one of them).  The slip share u / v_COM is reported per group with
the constant-ell prediction 5 lambda / (2 + 5 lambda), lambda = ell / h_flow (a function of h only).

Second slip law, slip length proportional to the flowing thickness (model ``slip_proportional``):
ell = lambda h_flow with one lambda for every flow, i.e. a constant slip share
u_slip / v_COM,inf = s = 5 lambda / (2 + 5 lambda) (lambda = 2 s / (5 (1 - s))).  The theory's slip
velocity is then u = lambda (h_flow / d) B sqrt(g h_flow) = lambda x', x' = x h_flow / d, and lambda
is fitted exactly as s above (same measured slip velocity, same sigma, same weighting, same
inflation by chi^2/dof and the same propagation of (mu0, beta, nu), h_flow = mass_h / nu included);
its constancy test is the same chi^2 of lambda_g = u_g / x'_g and the same slopes against theta and h.
Each case's theory gets slip_length_d = lambda h_flow / d (``Model.rheology_at``).
Slip model of the figures (``Calibration.slip_model``, ``figure_slip_model`` in rheology.json, the
"slip" column of Figure 3 and the calibration aims): the one of the two fitted to the same slip
velocity with the lower chi^2/dof; with one thickness in the fit the two laws are the same function
of theta and cannot be told apart, and the constant slip length is kept.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats

from analysis.science import ensemble
from analysis.science.models import (PAPER, SLIP, SLIP_PROP, Model, flowing_thickness, mass_thickness,
                                     slip_share)

# Defaults (documented in the module docstring and in rheology.json).
N_TOP_D = 3.0
N_BASE_D = 3.0
WINDOW_BINS = 5
STEADY_TOL = 0.05
MIN_SNAPSHOTS = 3
SLIP_VELOCITY = "apparent"
SLIP_FIRST = "slip_first_layer"
AIM_REL = 0.05  # the calibration check's aim: steady v_COM within 5 %
AVERAGE_KEYS = ("average", "profiles_average")


# ----------------------------------------------------------------------------- helpers
def profiles_averaging(attrs) -> str:
    """'window' if the profiles file holds block averages over the final steady window, else 'snapshot'.

    Read from the profiles.h5 attribute ``average`` (``analysis.post.h5io.write_profiles``; also
    accepted: ``profiles_average``, the config key); missing means snapshots (older files).
    """
    for k in AVERAGE_KEYS:
        v = attrs.get(k)
        if isinstance(v, bytes):
            v = v.decode()
        if isinstance(v, str) and v.strip().lower() in ("window", "snapshot"):
            return v.strip().lower()
    return "snapshot"


def steady_start(time, v_com, tol=STEADY_TOL, final_window_s=None) -> float:
    """First time t_start after which |v_COM - v_final| <= tol |v_final| for all later samples.

    v_final is the mean of v_COM over the last ``final_window_s`` seconds (default: last 10 %
    of the run).  Returns the last time if the run never settles (caller keeps min snapshots).
    """
    t = np.asarray(time, float)
    v = np.asarray(v_com, float)
    if t.size == 0:
        raise ValueError("empty COM series")
    if final_window_s is None:
        final_window_s = 0.1 * (t[-1] - t[0])
    last = t >= t[-1] - final_window_s
    v_final = float(np.mean(v[last]))
    bad = np.abs(v - v_final) > tol * abs(v_final)
    if not np.any(bad):
        return float(t[0])
    i = int(np.nonzero(bad)[0][-1])
    return float(t[min(i + 1, t.size - 1)])


def select_snapshots(prof_time, t_start, min_snapshots=MIN_SNAPSHOTS) -> np.ndarray:
    """Indices of profile snapshots at t >= t_start (at least the last ``min_snapshots``)."""
    pt = np.asarray(prof_time, float)
    idx = np.nonzero(pt >= t_start - 1e-9)[0]
    if idx.size < min_snapshots:
        idx = np.arange(max(0, pt.size - min_snapshots), pt.size)
    return idx


def shear_rate(y, v, window=WINDOW_BINS) -> np.ndarray:
    """gamma_dot = -dv/dy [1/s] by a least-squares line through ``window`` bins centred on each bin.

    ``v`` may be (ny,) or (nt, ny).  Near the ends the window is truncated (one-sided);
    bins with fewer than 3 points get NaN.
    """
    y = np.asarray(y, float)
    v = np.asarray(v, float)
    if window < 3 or window % 2 == 0:
        raise ValueError(f"window must be an odd number >= 3, got {window}")
    half = window // 2
    out = np.full(v.shape, np.nan)
    for i in range(y.size):
        lo, hi = max(0, i - half), min(y.size, i + half + 1)
        if hi - lo < 3:
            continue
        yy = y[lo:hi] - y[lo:hi].mean()
        vv = v[..., lo:hi]
        out[..., i] = -np.sum(yy * (vv - vv.mean(axis=-1, keepdims=True)), axis=-1) / np.sum(yy * yy)
    return out


def overburden(y, nu, rho_p, bin_height) -> np.ndarray:
    """int_{top}^{y_i} rho dy' [kg/m^2] at bin centres: all bins above plus half of the own bin."""
    nu = np.asarray(nu, float)
    m = nu * rho_p * bin_height
    return np.cumsum(m, axis=-1) - 0.5 * m


def free_surface(y, nu) -> float:
    """Depth [m] where the (time-averaged) solid fraction first reaches half its bulk value."""
    y = np.asarray(y, float)
    nu = np.asarray(nu, float)
    ref = 0.5 * np.nanmedian(nu[nu > 0.2 * np.nanmax(nu)])
    i = int(np.argmax(nu >= ref))
    if i == 0:
        return float(y[0])
    # linear interpolation between bins i-1 and i
    f = (ref - nu[i - 1]) / (nu[i] - nu[i - 1])
    return float(y[i - 1] + f * (y[i] - y[i - 1]))


def _sem_rows(x) -> float:
    """Standard error over snapshots (rows) of per-snapshot values; NaN with < 2 finite values."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size > 1 else float("nan")


def _line_slope(y, v) -> np.ndarray:
    """-dv/dy of a least-squares line through the columns of v (..., ny) at positions y (ny,)."""
    yy = y - y.mean()
    vv = v - v.mean(axis=-1, keepdims=True)
    return -np.sum(yy * vv, axis=-1) / np.sum(yy * yy)


@dataclass
class SteadyCase:
    """Measured rheology of one steady DEM case (time-averaged profiles, SI units)."""

    case: str
    theta: float
    h: float
    h_d: float
    d: float
    t_start: float
    n_snapshots: int
    y: np.ndarray
    v: np.ndarray
    nu: np.ndarray
    gamma_dot: np.ndarray
    N: np.ndarray
    tau: np.ndarray
    I: np.ndarray
    mu: np.ndarray
    bulk: np.ndarray
    y_top: float
    I_mean: float
    I_err: float
    nu_mean: float
    nu_err: float
    v_com_final: float
    attrs: dict = field(default_factory=dict, repr=False)
    options: dict = field(default_factory=dict, repr=False)
    scene: str = ""
    seed: int | None = None
    averaging: str = "snapshot"
    v_com_time_sem: float = float("nan")
    mass_h: float = float("nan")
    v_snap: np.ndarray | None = field(default=None, repr=False)
    u_first: float = float("nan")
    u_first_err: float = float("nan")
    y_first: float = float("nan")
    gd_base_local: float = float("nan")
    gd_base_local_err: float = float("nan")
    slip: dict = field(default_factory=dict)

    @property
    def group(self) -> str:
        return ensemble.group_name(self.case)

    def summary(self) -> dict:
        out = {"scene": self.scene, "case": self.case, "fidelity": str(self.attrs.get("fidelity", "")),
               "group": self.group, "seed": self.seed,
               "theta": self.theta, "h": self.h, "h_d": self.h_d,
               "mu": math.tan(math.radians(self.theta)), "I_mean": self.I_mean, "I_err": self.I_err,
               "nu_mean": self.nu_mean, "nu_err": self.nu_err, "t_start": self.t_start,
               "n_snapshots": self.n_snapshots, "profiles_average": self.averaging,
               "steady_window_from": self.options.get("steady_window_from", ""),
               "n_bulk_bins": int(np.sum(self.bulk)),
               "v_com_final": self.v_com_final, "v_com_time_sem": self.v_com_time_sem,
               "u_first": self.u_first, "u_first_err": self.u_first_err,
               "gd_base_local": self.gd_base_local, "gd_base_local_err": self.gd_base_local_err,
               "ell_local_d": self.ell_local_d,
               "v_bulk_bottom": float(self.v[np.nonzero(self.bulk)[0][-1]]),
               "I_bulk_min": float(np.nanmin(self.I[self.bulk])), "I_bulk_max": float(np.nanmax(self.I[self.bulk]))}
        out.update(self.slip)
        return out

    @property
    def ell_local_d(self) -> float:
        """u_first / gamma_base (local) in grain diameters."""
        if not (math.isfinite(self.gd_base_local) and self.gd_base_local > 0):
            return float("nan")
        return float(self.u_first / self.gd_base_local / self.d)


def steady_window_start(com, attrs, com_attrs=None, tol=STEADY_TOL) -> tuple[float, str]:
    """Start [s] of the steady window and where it comes from.

    The DEM's own steady window when the files say it (``steady_window_start`` of com.h5, set by
    the steady stop; else ``window_start`` of a window-averaged profiles.h5), otherwise
    ``steady_start`` on the v_COM series (the last time v_COM left the ``tol`` band of its final value).
    """
    for src, a, key in (("com.h5 steady_window_start", com_attrs or {}, "steady_window_start"),
                        ("profiles.h5 window_start", attrs, "window_start")):
        v = a.get(key)
        if v is not None and not (isinstance(v, str) and v == "none"):
            return float(v), src
    win = attrs.get("steady_window_s")
    t0 = steady_start(com["time"], com["v_com"], tol=tol,
                      final_window_s=float(win) if win not in (None, "none") else None)
    return t0, f"v_COM within {tol:g} of its final value"


def measure_case(com, profiles, attrs, n_top=N_TOP_D, n_base=N_BASE_D, window=WINDOW_BINS,
                 tol=STEADY_TOL, min_snapshots=MIN_SNAPSHOTS, com_attrs=None) -> SteadyCase:
    """Bulk rheology and basal facts of one steady case from loaded ``com.h5`` and ``profiles.h5`` datasets.

    ``attrs`` are the profiles file attributes (theta [deg], h [m], d [m], rho_p, g, bin_height);
    ``com_attrs`` (optional) those of com.h5, for the DEM's steady window (``steady_window_start``).
    """
    theta = float(attrs["theta"])
    h = float(attrs["h"])
    d = float(attrs["d"])
    rho_p = float(attrs["rho_p"])
    g = float(attrs["g"])
    dy = float(attrs.get("bin_height", np.median(np.diff(profiles["y"]))))
    y = np.asarray(profiles["y"], float)
    t0, t0_source = steady_window_start(com, attrs, com_attrs, tol)
    averaging = profiles_averaging(attrs)
    vx_all = np.atleast_2d(np.asarray(profiles["vx"], float))
    if averaging == "window":
        idx = np.arange(vx_all.shape[0])
    else:
        idx = select_snapshots(profiles["time"], t0, min_snapshots)
    vx = vx_all[idx]
    nus = np.atleast_2d(np.asarray(profiles["solid_fraction"], float))[idx]
    th = math.radians(theta)
    # per snapshot: stresses, shear rate and I
    w = overburden(y, nus, rho_p, dy)
    N_t = g * math.cos(th) * w
    gd_t = shear_rate(y, vx, window)
    with np.errstate(divide="ignore", invalid="ignore"):
        I_t = gd_t * d / np.sqrt(N_t / rho_p)
    # time-averaged profiles
    v = vx.mean(axis=0)
    nu = nus.mean(axis=0)
    wbar = overburden(y, nu, rho_p, dy)
    N = g * math.cos(th) * wbar
    tau = g * math.sin(th) * wbar
    gd = shear_rate(y, v, window)
    with np.errstate(divide="ignore", invalid="ignore"):
        I = gd * d / np.sqrt(N / rho_p)
        mu = np.where(N > 0, tau / N, np.nan)
    y_top = free_surface(y, nu)
    bulk = (y >= y_top + n_top * d) & (y <= h - n_base * d) & np.isfinite(I)
    if np.sum(bulk) < 2:
        raise ValueError(f"case {attrs.get('case')}: fewer than 2 bulk bins (h = {h:.3g} m, "
                         f"surface {y_top:.3g} m, exclusions {n_top} d + {n_base} d)")
    Ik = np.nanmean(I_t[:, bulk], axis=1)  # bulk-mean I per snapshot
    nk = np.mean(nus[:, bulk], axis=1)
    ns = len(idx)
    nu_bulk = float(np.mean(nk))
    # the base: lowest flowing bin (first grain layer) and the local basal shear rate
    flowing = (nu >= 0.5 * nu_bulk) & (y <= h + 0.5 * dy)
    u_first = u_first_err = y_first = gdb = gdb_err = float("nan")
    if np.any(flowing):
        i1 = int(np.nonzero(flowing)[0][-1])
        y_first = float(y[i1])
        u_first = float(v[i1])
        u_first_err = _sem_rows(vx[:, i1])
        near = flowing & (y >= h - n_base * d)
        if np.sum(near) >= 2:
            gdb = float(_line_slope(y[near], v[near]))
            gdb_err = _sem_rows(_line_slope(y[near], vx[:, near]))
    tc = np.asarray(com["time"], float)
    sel = tc >= t0
    vsel = np.asarray(com["v_com"], float)[sel]
    seed = attrs.get("seed")
    return SteadyCase(
        case=str(attrs.get("case", "")), theta=theta, h=h, h_d=float(attrs.get("h_d", h / d)), d=d,
        t_start=float(t0), n_snapshots=int(ns), y=y, v=v, nu=nu, gamma_dot=gd, N=N, tau=tau, I=I, mu=mu,
        bulk=bulk, y_top=y_top, I_mean=float(np.mean(Ik)), I_err=_sem_rows(Ik), nu_mean=nu_bulk,
        nu_err=_sem_rows(nk), v_com_final=float(np.mean(vsel)), attrs=dict(attrs),
        options={"n_top_d": float(n_top), "n_base_d": float(n_base), "window_bins": int(window),
                 "steady_tol": float(tol), "min_snapshots": int(min_snapshots), "steady_window_from": t0_source},
        scene=str(attrs.get("scene", "")), seed=None if seed in (None, "none") else int(seed), averaging=averaging,
        v_com_time_sem=ensemble.block_sem(vsel), mass_h=mass_thickness(attrs), v_snap=vx,
        u_first=u_first, u_first_err=u_first_err, y_first=y_first, gd_base_local=gdb, gd_base_local_err=gdb_err,
    )


def measure_slip(c: SteadyCase, h_flow: float) -> dict:
    """Apparent slip of one case: fit v = A [1 - (y'/h_flow)^{3/2}] + u_app on its bulk bins.

    y' = y - (h - h_flow) is the depth below the theory's surface (the base stays at y = h).
    Returns h_flow, u_app [m/s] and its error (time standard error over snapshots, or the
    least-squares error with one averaged profile), v_top_fit = A, gd_base_bulk = 3 A / (2 h_flow)
    [1/s], u_app_over_vcom and u_first_over_vcom.
    """
    yb = c.y[c.bulk]
    yp = np.clip(yb - (c.h - h_flow), 0.0, h_flow)
    X = np.column_stack([1.0 - (yp / h_flow) ** 1.5, np.ones_like(yp)])
    coef, res, rank, _ = np.linalg.lstsq(X, c.v[c.bulk], rcond=None)
    A, u = float(coef[0]), float(coef[1])
    err = float("nan")
    if c.v_snap is not None and c.v_snap.shape[0] > 1:
        per = np.linalg.lstsq(X, c.v_snap[:, c.bulk].T, rcond=None)[0]
        err = _sem_rows(per[1])
    elif yb.size > 2:
        r = c.v[c.bulk] - X @ coef
        s2 = float(np.sum(r * r) / (yb.size - 2))
        err = float(math.sqrt(s2 * np.linalg.inv(X.T @ X)[1, 1]))
    vc = c.v_com_final
    return {"h_flow": float(h_flow), "h_flow_d": float(h_flow / c.d), "u_app": u, "u_app_err": err,
            "v_top_fit": A, "gd_base_bulk": 1.5 * A / h_flow,
            "u_app_over_vcom": u / vc if vc else float("nan"),
            "u_first_over_vcom": c.u_first / vc if vc else float("nan")}


# ----------------------------------------------------------------------------- fits
def _inflate(cov, chi2, dof):
    s = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return cov * s


def fit_linear(I, mu, sigma_I=None) -> dict:
    """Eq. 5, mu = mu0 + beta I, fitted as I = (mu - mu0)/beta (noise in I), weighted least squares.

    Returns mu0, beta, their standard errors, covariance and correlation, chi2, dof.  With
    ``sigma_I`` the errors are absolute and inflated by chi2/dof when that exceeds 1; without
    it they come from the residual scatter.
    """
    I = np.asarray(I, float)
    mu = np.asarray(mu, float)
    if I.size < 2 or np.unique(mu).size < 2:
        raise ValueError("need at least two distinct friction values (angles) to fit mu0 and beta")
    # start from the ordinary least squares line mu = a + b I
    b0, a0 = np.polyfit(I, mu, 1) if np.ptp(I) > 0 else (0.5, float(np.mean(mu)))
    if not b0 > 0:
        b0 = 0.5
    f = lambda m, mu0, beta: (m - mu0) / beta  # noqa: E731
    absolute = sigma_I is not None
    sig = np.asarray(sigma_I, float) if absolute else None
    p, cov = optimize.curve_fit(f, mu, I, p0=[a0, b0], sigma=sig, absolute_sigma=absolute, maxfev=20000)
    res = I - f(mu, *p)
    chi2 = float(np.sum((res / sig) ** 2)) if absolute else float(np.sum(res**2))
    dof = I.size - 2
    if absolute:
        cov = _inflate(cov, chi2, dof)
    if not np.all(np.isfinite(cov)):  # two points and no sigma: exact line, no error estimate
        cov = np.full((2, 2), np.nan)
    err = np.sqrt(np.diag(cov))
    corr = float(cov[0, 1] / (err[0] * err[1])) if np.all(err > 0) else float("nan")
    return {"mu0": float(p[0]), "beta": float(p[1]), "mu0_err": float(err[0]), "beta_err": float(err[1]),
            "cov": cov.tolist(), "corr_mu0_beta": corr, "chi2": chi2, "dof": int(dof),
            "chi2_dof": chi2 / dof if dof > 0 else float("nan"), "weighted": bool(absolute),
            "n_points": int(I.size)}


def mu_saturating(I, mu_s, mu_2, I0):
    """mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0 / I) (Jop, Forterre & Pouliquen 2006)."""
    I = np.asarray(I, float)
    return mu_s + (mu_2 - mu_s) / (1.0 + I0 / I)


def fit_saturating(I, mu, sigma_I=None) -> dict:
    """Fit mu_s, mu_2, I0 of the saturating law, as I = I0 (mu - mu_s)/(mu_2 - mu).

    Uses every bulk point (depth-resolved), so more I range than one point per angle.
    Returns the parameters, errors and whether the fit converged (``ok``).
    """
    I = np.asarray(I, float)
    mu = np.asarray(mu, float)
    ok = np.isfinite(I) & np.isfinite(mu) & (I > 0)
    I, mu = I[ok], mu[ok]
    sig = None if sigma_I is None else np.asarray(sigma_I, float)[ok]

    def f(m, mu_s, mu_2, I0):
        return I0 * (m - mu_s) / np.maximum(mu_2 - m, 1e-9)

    lin = fit_linear(I, mu) if np.unique(mu).size >= 2 else None
    mu_s0 = lin["mu0"] if lin else float(np.min(mu)) - 0.05
    mu_s0 = min(mu_s0, float(np.min(mu)) - 1e-3)
    p0 = [mu_s0, max(float(np.max(mu)) + 0.3, 0.6), 0.3]
    try:
        p, cov = optimize.curve_fit(f, mu, I, p0=p0, sigma=sig, absolute_sigma=sig is not None,
                                    bounds=([0.0, float(np.max(mu)) + 1e-3, 1e-6], [float(np.min(mu)), 5.0, 100.0]),
                                    maxfev=20000)
        err = np.sqrt(np.diag(cov))
        good = bool(np.all(np.isfinite(err)))
    except (RuntimeError, ValueError) as exc:  # pragma: no cover - reported, not raised
        return {"ok": False, "message": str(exc)}
    return {"ok": good, "mu_s": float(p[0]), "mu_2": float(p[1]), "I0": float(p[2]),
            "mu_s_err": float(err[0]), "mu_2_err": float(err[1]), "I0_err": float(err[2]),
            "n_points": int(I.size)}


def linear_range(lin: dict, sat: dict, tol=0.01, I_max=1.0) -> tuple[float, float]:
    """Range of I over which Eq. 5 and the saturating law agree within ``tol`` in mu.

    Scanned on a log grid 1e-4 <= I <= I_max; returns (I_lo, I_hi) of the largest contiguous
    interval (NaN, NaN if none).
    """
    if not sat.get("ok"):
        return float("nan"), float("nan")
    Ig = np.logspace(-4, math.log10(I_max), 2000)
    diff = np.abs(lin["mu0"] + lin["beta"] * Ig - mu_saturating(Ig, sat["mu_s"], sat["mu_2"], sat["I0"]))
    good = diff <= tol
    if not np.any(good):
        return float("nan"), float("nan")
    # largest contiguous run of good points
    best, start = (0, 0), None
    for i, gflag in enumerate(np.append(good, False)):
        if gflag and start is None:
            start = i
        if not gflag and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    return float(Ig[best[0]]), float(Ig[best[1] - 1])


def _group_sigma(sem_seeds, time_errs, n):
    """max(sem over seeds, sqrt(sum time_err^2)/n), ignoring NaNs; NaN if neither is known."""
    te = np.asarray([e for e in time_errs if e is not None and math.isfinite(e)], float)
    prop = float(math.sqrt(np.sum(te**2)) / n) if te.size == n and n > 0 else float("nan")
    cands = [x for x in (sem_seeds, prop) if math.isfinite(x)]
    return max(cands) if cands else float("nan")


def _slip_x(theta, mass_h, g, p, d=None) -> np.ndarray:
    """x = B(theta) sqrt(g h_flow) [m/s] per group, h_flow = mass_h / nu: the theory's u_slip per unit s.

    With ``d`` [m] (slip length proportional to h_flow): x' = x h_flow / d, the u_slip per unit lambda.
    """
    from theory import B_coefficient, Rheology

    rh = Rheology(mu0=p[0], beta=p[1], nu=p[2])
    th = np.asarray(theta, float)
    hf = np.asarray(mass_h, float) / p[2]
    x = np.asarray(B_coefficient(th, rh), float) * np.sqrt(g * hf)
    return x if d is None else x * hf / float(d)


def fit_slip_length(u, sigma_u, theta, mass_h, g, p, cov_p, d=None) -> dict:
    """Weighted least-squares s = ell/d in u = s B(theta) sqrt(g h_flow), with (mu0, beta, nu) propagated.

    u, sigma_u, theta, mass_h (= h_settled nu_settled): one entry per group; p = (mu0, beta, nu)
    and cov_p their 3 x 3 covariance.  Returns s, s_err (all sources), s_err_data (slip data
    only), chi2, dof, cov4 (covariance of mu0, beta, nu, s), and the per-group s_g, s_g_err.
    With ``d`` [m] the law is the proportional one, u = lambda (h_flow / d) B sqrt(g h_flow): the
    same fit gives s = lambda = ell / h_flow (dimensionless; ``law`` says which).
    """
    u = np.asarray(u, float)
    su = np.asarray(sigma_u, float)
    weighted = bool(np.all(np.isfinite(su) & (su > 0)))
    w = 1.0 / su**2 if weighted else np.ones_like(u)
    p = np.asarray(p, float)

    def s_of(q):
        x = _slip_x(theta, mass_h, g, q, d)
        return float(np.sum(w * u * x) / np.sum(w * x * x)), x

    s, x = s_of(p)
    res = u - s * x
    dof = u.size - 1
    chi2 = float(np.sum(w * res * res))
    var = 1.0 / float(np.sum(w * x * x))
    if weighted:
        var *= max(1.0, chi2 / dof) if dof > 0 else 1.0
    else:
        var = var * chi2 / dof if dof > 0 else float("nan")
    J = np.zeros(3)
    C = np.asarray(cov_p, float)
    for i in range(3):
        sd = math.sqrt(C[i, i]) if math.isfinite(C[i, i]) and C[i, i] > 0 else 0.0
        step = max(1e-3 * sd, 1e-7 * abs(p[i]), 1e-12)
        up, dn = p.copy(), p.copy()
        up[i] += step
        dn[i] -= step
        J[i] = (s_of(up)[0] - s_of(dn)[0]) / (2 * step)
    C4 = np.zeros((4, 4))
    C4[:3, :3] = C
    C4[:3, 3] = C4[3, :3] = C @ J
    C4[3, 3] = var + J @ C @ J
    with np.errstate(invalid="ignore", divide="ignore"):
        sg = u / x
        sge = (su if weighted else np.full_like(u, np.nan)) / x
    return {"s": s, "s_err": float(math.sqrt(C4[3, 3])) if math.isfinite(C4[3, 3]) else float("nan"),
            "s_err_data": float(math.sqrt(var)) if math.isfinite(var) else float("nan"),
            "chi2": chi2, "dof": int(dof), "chi2_dof": chi2 / dof if dof > 0 else float("nan"),
            "weighted": weighted, "cov4": C4, "s_g": sg, "s_g_err": sge, "x": x,
            "law": "constant" if d is None else "proportional"}


def _weighted_slope(x, y, sy):
    """Weighted least-squares slope of y on x and its standard error (NaN if < 3 points or 1 x value)."""
    x, y, sy = (np.asarray(a, float) for a in (x, y, sy))
    ok = np.isfinite(x) & np.isfinite(y)
    x, y, sy = x[ok], y[ok], sy[ok]
    if x.size < 3 or np.unique(x).size < 2:
        return float("nan"), float("nan")
    w = 1.0 / sy**2 if np.all(np.isfinite(sy) & (sy > 0)) else np.ones_like(y)
    coef, cov, chi2, dof = ensemble.weighted_line(x, y, w)
    cov = cov * (max(1.0, chi2 / dof) if np.all(np.isfinite(sy) & (sy > 0)) else chi2 / dof)
    return float(coef[1]), float(math.sqrt(cov[1, 1]))


def constant_slip_test(fit: dict, theta, h_d, quantity="slip length", unit="d") -> dict:
    """Does one slip length describe every group?  chi^2 about the constant and slopes vs theta, h.

    ``quantity``, ``unit``: what the fitted constant is called in the verdict and its unit ("slip
    length", "d"; for the proportional law "slip ratio λ = ℓ/h_flow (one slip share)", "").
    """
    sg, se = np.asarray(fit["s_g"]), np.asarray(fit["s_g_err"])
    s = fit["s"]
    out = {"n_groups": int(sg.size)}
    if sg.size < 2:
        out.update(verdict=f"one steady flow: a constant {quantity} cannot be tested", constant=None)
        return out
    if np.all(np.isfinite(se) & (se > 0)):
        chi2 = float(np.sum(((sg - s) / se) ** 2))
        dof = sg.size - 1
        p = float(stats.chi2.sf(chi2, dof))
    else:
        chi2, dof, p = float("nan"), sg.size - 1, float("nan")
    st, st_err = _weighted_slope(theta, sg, se)
    sh, sh_err = _weighted_slope(h_d, sg, se)
    out.update(chi2=chi2, dof=int(dof), p_value=p, slope_per_deg=st, slope_per_deg_err=st_err,
               slope_per_d=sh, slope_per_d_err=sh_err,
               h_resolved=bool(np.unique(np.asarray(h_d, float)).size >= 2),
               theta_resolved=bool(np.unique(np.asarray(theta, float)).size >= 2))
    u_ = f"{unit} " if unit else ""
    trend = [f"{name} {v:+.3g} ± {e:.2g} {u_}per {per}" for name, v, e, per in
             (("vs θ:", st, st_err, "degree"), ("vs h:", sh, sh_err, "d of thickness"))
             if math.isfinite(v) and math.isfinite(e) and abs(v) > 2 * e]
    if not math.isfinite(p):
        verdict = "per-flow errors unknown (one seed, averaged profiles): constancy not tested"
        constant = None
    elif p >= 0.01 and not trend:
        verdict = (f"a constant {quantity} describes the steady flows (χ²/dof = {chi2 / dof:.2f}, p = {p:.2g})")
        constant = True
    else:
        verdict = (f"a constant {quantity} does NOT describe the steady flows (χ²/dof = {chi2 / dof:.2f}, "
                   f"p = {p:.2g}" + ("; trend " + "; ".join(trend) if trend else "") + ")")
        constant = False
    if not out["h_resolved"]:
        verdict += "; one thickness only: the scaling with h is not tested"
    out.update(verdict=verdict, constant=constant)
    return out


# ----------------------------------------------------------------------------- calibration
def _clean(x):
    """JSON-safe copy: numpy -> Python, NaN/inf -> None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


@dataclass
class Calibration:
    """Result of ``calibrate``: the paper's law (top-level numbers), every model with its covariance,
    the slip diagnostics, per-case and per-group (ensemble) rows."""

    mu0: float
    beta: float
    nu: float
    mu0_err: float
    beta_err: float
    nu_err: float
    linear: dict
    saturating: dict
    linear_range_I: tuple
    cases: list
    settings: dict
    models: dict = field(default_factory=dict)
    slip: dict = field(default_factory=dict)
    groups: list = field(default_factory=list)
    holdout: list = field(default_factory=list)
    slip_model: str = SLIP
    slip_model_choice: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        fit_cases = [c for c in self.cases if c.get("in_fit", True)]
        out = {
            "schema": "longrunout.rheology/2",
            "default_model": PAPER,
            "figure_slip_model": self.slip_model,
            "slip_model_choice": self.slip_model_choice,
            "mu0": self.mu0, "beta": self.beta, "nu": self.nu,
            "mu0_err": self.mu0_err, "beta_err": self.beta_err, "nu_err": self.nu_err,
            "slip_length_d": 0.0,
            "models": {name: m.to_json() for name, m in self.models.items()},
            "flowing_thickness": {"definition": "h_flow = h_settled nu_settled / nu_flow (mass per unit width "
                                                "/ (rho_p nu_flow)); the theory gets (h_flow, nu_flow)",
                                  "nu_flow": self.nu},
            "slip": self.slip,
            "linear": self.linear, "saturating": self.saturating, "linear_range_I": list(self.linear_range_I),
            "angles_deg": sorted({c["theta"] for c in fit_cases}),
            "thicknesses_d": sorted({c["h_d"] for c in fit_cases}),
            "thicknesses_m": sorted({round(c["h"], 6) for c in fit_cases}),
            "n_seeds": sorted({int(g["n_seeds"]) for g in self.groups if g.get("in_fit")}),
            "holdout": list(self.holdout),
            "groups": self.groups, "cases": self.cases, "settings": self.settings,
        }
        return _clean(out)

    def model(self, name=PAPER) -> Model:
        return self.models[name]

    def rheology(self, model=PAPER, h_flow=None):
        """theory.Rheology of a model; a proportional slip model needs the case's h_flow [m]."""
        return self.models[model].rheology_at(h_flow, self.settings.get("d"))


def _cov_finite(C, note_list, what):
    C = np.asarray(C, float)
    if not np.all(np.isfinite(C)):
        note_list.append(f"{what}: no error estimate (too few points for the scatter); covariance set to 0")
        return np.where(np.isfinite(C), C, 0.0)
    return C


def _group_stats(g: list[SteadyCase], key, err_key=None) -> tuple[float, float, float]:
    """(mean over seeds, sem over seeds, sigma for a fit) of attribute/slip key over a group."""
    def val(c, k):
        return getattr(c, k) if hasattr(c, k) else c.slip.get(k, float("nan"))
    s = ensemble.mean_sem([val(c, key) for c in g])
    errs = [val(c, err_key) for c in g] if err_key else []
    sig = _group_sigma(s["sem"], errs, s["n"]) if err_key else s["sem"]
    return s["mean"], s["sem"], sig


GROUP_KEYS = (("I_mean", "I_err"), ("nu_mean", "nu_err"), ("v_com_final", "v_com_time_sem"),
              ("u_first", "u_first_err"), ("u_app", "u_app_err"), ("gd_base_local", "gd_base_local_err"),
              ("gd_base_bulk", None), ("ell_local_d", None), ("u_app_over_vcom", None),
              ("u_first_over_vcom", None), ("h_flow_d", None), ("mass_h", None))


def group_rows(cases: list[SteadyCase], in_fit) -> list[dict]:
    """One row per ensemble group (seeds pooled): mean, sem (NaN for one seed), fit sigma, resolved = 2 sem."""
    flag = {id(c): bool(f) for c, f in zip(cases, in_fit)}
    rows = []
    for g in ensemble.group(cases, attrs_of=lambda c: c.attrs):
        c0 = g[0]
        r = {"scene": c0.scene, "group": c0.group, "h_d": c0.h_d, "theta": c0.theta,
             "in_fit": flag[id(c0)], "n_seeds": len(g), "seeds": " ".join(str(c.seed) for c in g)}
        for key, err in GROUP_KEYS:
            m, s, sig = _group_stats(g, key, err)
            r[f"{key}_mean"], r[f"{key}_sem"], r[f"{key}_sigma"] = m, s, sig
            r[f"{key}_resolved"] = 2 * s if math.isfinite(s) else float("nan")
        rows.append(r)
    return rows


PROP_QUANTITY = "slip ratio λ = ℓ/h_flow (one slip share)"
SLIP_CHOICE_RULE = ("the slip model with the lower χ²/dof of its fit to the measured slip velocity; with one "
                    "thickness in the fit the two laws cannot be told apart and the constant slip length is kept")


def choose_slip_model(fits: dict, h_d) -> dict:
    """Which slip law the figures use: {name: fit} of laws fitted to the same slip velocity -> the lower chi^2/dof.

    The constant slip length (``SLIP``) is kept on ties, when a chi^2/dof is unknown, and when the
    fitted flows have one thickness only (the laws then differ by the 0.2 % seed scatter of h_flow).
    """
    chi = {k: f.get("chi2_dof", float("nan")) for k, f in fits.items()}
    n_h = int(np.unique(np.round(np.asarray(h_d, float), 6)).size)
    best = SLIP
    if n_h >= 2 and all(math.isfinite(v) for v in chi.values()):
        best = min(chi, key=lambda k: (chi[k], k != SLIP))
    reason = (f"lower χ²/dof ({', '.join(f'{k} {v:.3g}' for k, v in chi.items())})" if n_h >= 2
              else "one thickness in the fit: the slip laws are not distinguished, constant ℓ kept")
    return {"chosen": best, "rule": SLIP_CHOICE_RULE, "chi2_dof": chi, "n_thicknesses": n_h, "reason": reason}


def _numerics_of(cases: list[SteadyCase]) -> dict:
    """``fidelity``, ``E`` and ``dt_factor`` of the fitted cases, for ``settings``, and ``fidelities``:
    E, dt_factor and the thicknesses of each fidelity.  A scene may run its thicknesses at different
    fidelities (``scenes.<s>.fidelity_by_h``): ``fidelity`` then joins their names and ``E``,
    ``dt_factor`` are None where the fidelities disagree (``fidelities`` gives each)."""
    by: dict[str, dict] = {}
    for c in cases:
        a = c.attrs
        f = by.setdefault(str(a.get("fidelity", "")), {
            "E": float(a["E"]) if "E" in a else None,
            "dt_factor": float(a["dt_factor"]) if "dt_factor" in a else None, "h_d": []})
        if c.h_d not in f["h_d"]:
            f["h_d"].append(c.h_d)
    for f in by.values():
        f["h_d"].sort()

    def one(key):
        values = {f[key] for f in by.values()}
        return values.pop() if len(values) == 1 else None

    return {"fidelity": ",".join(by), "E": one("E"), "dt_factor": one("dt_factor"), "fidelities": by}


def calibrate(cases: list[SteadyCase], tol_linear=0.01, in_fit=None, slip_velocity=SLIP_VELOCITY) -> Calibration:
    """Fit Eq. 5 (group means over seeds), nu_flow, the slip law and the saturating law.

    ``in_fit``: one flag per case (default all True); cases with False are measured and
    reported (``groups``, the calibration check) but not fitted: the hold-out.
    ``slip_velocity``: "apparent" (default) or "first_layer", which measured slip velocity the
    model ``slip`` is fitted to (module docstring); the other is fitted too, as ``slip_first_layer``
    (or, for "first_layer", as ``slip_apparent``).
    """
    if slip_velocity not in ("apparent", "first_layer"):
        raise ValueError(f"slip_velocity must be 'apparent' or 'first_layer', got {slip_velocity!r}")
    in_fit = [True] * len(cases) if in_fit is None else [bool(f) for f in in_fit]
    if len(in_fit) != len(cases):
        raise ValueError(f"in_fit has {len(in_fit)} flags for {len(cases)} cases")
    fit_cases = [c for c, f in zip(cases, in_fit) if f]
    fit_groups = ensemble.group(fit_cases, attrs_of=lambda c: c.attrs)
    thetas = sorted({g[0].theta for g in fit_groups})
    if len(thetas) < 2:
        raise ValueError(f"need steady cases at >= 2 angles, got {len(fit_cases)} case(s) at {thetas}")
    notes: list[str] = []
    mu = np.array([math.tan(math.radians(g[0].theta)) for g in fit_groups])
    I_pts = [_group_stats(g, "I_mean", "I_err") for g in fit_groups]
    I = np.array([p[0] for p in I_pts])
    sI = np.array([p[2] for p in I_pts])
    if not np.all(np.isfinite(sI) & (sI > 0)):
        sI = None
        notes.append("Eq. 5 fit unweighted: a group has no error estimate (one seed, averaged profile)")
    lin = fit_linear(I, mu, sI)
    nu_pts = [_group_stats(g, "nu_mean", "nu_err") for g in fit_groups]
    nus = np.array([p[0] for p in nu_pts])
    nerr = np.array([p[2] for p in nu_pts])
    nu = float(np.mean(nus))
    nu_err = float(max(np.std(nus, ddof=1) / math.sqrt(nus.size) if nus.size > 1 else 0.0,
                       math.sqrt(np.nansum(nerr**2)) / nus.size))
    # flowing thickness and the slip measurements of every case (fit and hold-out)
    for c in cases:
        c.slip = measure_slip(c, flowing_thickness(c.attrs, nu))
    cov3 = np.zeros((3, 3))
    cov3[:2, :2] = _cov_finite(lin["cov"], notes, "Eq. 5 fit")
    cov3[2, 2] = nu_err**2
    p3 = (lin["mu0"], lin["beta"], nu)
    g_ = float(cases[0].attrs.get("g", 9.81))
    th_g = np.array([g[0].theta for g in fit_groups])
    hd_g = np.array([g[0].h_d for g in fit_groups])
    mh_g = np.array([_group_stats(g, "mass_h")[0] for g in fit_groups])
    fits = {}
    for kind, key, err in (("apparent", "u_app", "u_app_err"), ("first_layer", "u_first", "u_first_err")):
        st = [_group_stats(g, key, err) for g in fit_groups]
        u = np.array([s[0] for s in st])
        su = np.array([s[2] for s in st])
        f = fit_slip_length(u, su, th_g, mh_g, g_, p3, cov3)
        f["constant_test"] = constant_slip_test(f, th_g, hd_g)
        f["u"], f["u_sigma"] = u, su
        fits[kind] = f
    d = float(cases[0].d)
    # the second slip law: slip length proportional to h_flow (one lambda = ell / h_flow, one slip share)
    fk = fits[slip_velocity]
    prop = fit_slip_length(fk["u"], fk["u_sigma"], th_g, mh_g, g_, p3, cov3, d=d)
    prop["constant_test"] = constant_slip_test(prop, th_g, hd_g, quantity=PROP_QUANTITY, unit="")
    prop["u"], prop["u_sigma"] = fk["u"], fk["u_sigma"]
    prop["slip_velocity"] = slip_velocity
    models = {PAPER: Model(PAPER, {"mu0": p3[0], "beta": p3[1], "nu": p3[2]}, cov3)}
    other = "first_layer" if slip_velocity == "apparent" else "apparent"
    other_name = SLIP_FIRST if other == "first_layer" else "slip_apparent"
    for name, kind in ((SLIP, slip_velocity), (other_name, other)):
        f = fits[kind]
        s = f["s"]
        if not s >= 0:
            notes.append(f"{name}: fitted slip length {s:.3g} d < 0 (DEM slower than the no-slip theory); clipped to 0")
            s = 0.0
        C4 = _cov_finite(f["cov4"], notes, f"{name} slip fit")
        models[name] = Model(name, {"mu0": p3[0], "beta": p3[1], "nu": p3[2], "slip_length_d": s}, C4)
    lam = prop["s"]
    if not lam >= 0:
        notes.append(f"{SLIP_PROP}: fitted slip ratio {lam:.3g} < 0 (DEM slower than the no-slip theory); clipped to 0")
        lam = 0.0
    models[SLIP_PROP] = Model(SLIP_PROP, {"mu0": p3[0], "beta": p3[1], "nu": p3[2], "slip_ratio": lam},
                              _cov_finite(prop["cov4"], notes, f"{SLIP_PROP} slip fit"))
    choice = choose_slip_model({SLIP: fits[slip_velocity], SLIP_PROP: prop}, hd_g)
    groups = group_rows(cases, in_fit)
    # slip share per group and its scaling with h and theta
    share = []
    s_app = models[SLIP].params["slip_length_d"]
    share_prop = slip_share(models[SLIP_PROP].params["slip_ratio"])
    for r in groups:
        hf = r["h_flow_d_mean"]
        lam_g = s_app / hf if hf else float("nan")
        share.append({"group": r["group"], "scene": r["scene"], "h_d": r["h_d"], "theta": r["theta"],
                      "in_fit": r["in_fit"], "u_app_over_vcom": r["u_app_over_vcom_mean"],
                      "u_app_over_vcom_sem": r["u_app_over_vcom_sem"],
                      "u_first_over_vcom": r["u_first_over_vcom_mean"],
                      "u_first_over_vcom_sem": r["u_first_over_vcom_sem"],
                      "constant_ell_prediction": 5 * lam_g / (2 + 5 * lam_g),
                      "proportional_prediction": share_prop})
    fit_share = [s for s in share if s["in_fit"]]
    scaling = {"per_group": share}
    hs = np.array([s["h_d"] for s in fit_share])
    for key in ("u_app_over_vcom", "u_first_over_vcom"):
        r_ = np.array([s[key] for s in fit_share])
        slope_t, slope_t_err = _weighted_slope([s["theta"] for s in fit_share], r_, np.full(r_.size, np.nan))
        if np.unique(hs).size >= 2 and np.all(r_ > 0):
            a, b = np.polyfit(np.log(hs), np.log(r_), 1)
            expo = float(a)
        else:
            expo = float("nan")
        scaling[key] = {"slope_per_deg": slope_t, "slope_per_deg_err": slope_t_err, "power_of_h": expo,
                        "note": "one thickness: h-scaling not measured" if np.unique(hs).size < 2 else ""}
    slip = {
        "slip_velocity": slip_velocity,
        "definition": "ell = s d; theory u_slip = ell * gamma_th = s B(theta) sqrt(g h_flow); s fitted to the "
                      "measured slip velocity of every steady group (module docstring of calibration.py)",
        "fits": {k: {kk: vv for kk, vv in f.items() if kk not in ("cov4", "x")} for k, f in fits.items()},
        "scaling": scaling,
        "verdict": fits[slip_velocity]["constant_test"]["verdict"],
        "proportional": {
            "definition": "ell = lambda h_flow (slip length proportional to the flowing thickness, one lambda "
                          "for every flow); u_slip = lambda (h_flow/d) B(theta) sqrt(g h_flow); slip share "
                          "u_slip / v_COM = 5 lambda / (2 + 5 lambda), constant; lambda fitted like s (same slip "
                          "velocity, same weights); each case's theory: slip_length_d = lambda h_flow / d",
            "lambda": prop["s"], "lambda_err": prop["s_err"],
            "share": slip_share(models[SLIP_PROP].params["slip_ratio"]),
            "share_err": models[SLIP_PROP].slip_share[1],
            **{kk: vv for kk, vv in prop.items() if kk not in ("cov4", "x")}},
        "verdict_proportional": prop["constant_test"]["verdict"],
        "figure_slip_model": choice["chosen"],
        "choice": choice,
    }
    Ib = np.concatenate([c.I[c.bulk] for c in fit_cases])
    mub = np.concatenate([c.mu[c.bulk] for c in fit_cases])
    sat = fit_saturating(Ib, mub)
    rng = linear_range(lin, sat, tol=tol_linear)
    a = fit_cases[0].attrs
    opts = fit_cases[0].options or {"n_top_d": N_TOP_D, "n_base_d": N_BASE_D, "window_bins": WINDOW_BINS,
                                    "steady_tol": STEADY_TOL, "min_snapshots": MIN_SNAPSHOTS}
    settings = {**opts, "linear_tol_mu": tol_linear, "slip_velocity": slip_velocity,
                "I_range_data": [float(np.nanmin(Ib)), float(np.nanmax(Ib))],
                "scene": ",".join(dict.fromkeys(c.scene for c in fit_cases)),
                **_numerics_of(fit_cases),
                "d": d, "rho_p": float(a.get("rho_p", float("nan"))),
                "lammps_version": str(a.get("lammps_version", "")),
                "profiles_average": sorted({c.averaging for c in cases}),
                "group_sigma": "max(sem over seeds, sqrt(sum sigma_t^2)/n)", "notes": notes}
    rows = []
    for c, f in zip(cases, in_fit):
        r = c.summary()
        r["in_fit"] = bool(f)
        rows.append(r)
    holdout = [c.case if not c.scene else f"{c.scene}/{c.case}" for c, f in zip(cases, in_fit) if not f]
    return Calibration(mu0=lin["mu0"], beta=lin["beta"], nu=nu, mu0_err=lin["mu0_err"], beta_err=lin["beta_err"],
                       nu_err=nu_err, linear=lin, saturating=sat, linear_range_I=rng, cases=rows, settings=settings,
                       models=models, slip=_clean(slip), groups=groups, holdout=holdout,
                       slip_model=choice["chosen"], slip_model_choice=_clean(choice))


# ----------------------------------------------------------------------------- calibration check
CHECK_NOTES = [
    "Calibration check: steady v_COM of every steady flow, DEM against the calibrated models.",
    "DEM: v_com_dem_mean ± v_com_dem_sem = mean ± standard error over seeds of each seed's mean v_COM over its "
    "steady window (sem = NaN with one seed: not resolved); v_com_dem_time_sem = block standard error within "
    "the window (5 blocks), combined over seeds; resolved = 2 sem over seeds.",
    "Models: theory.steady_com_velocity(h_flow, d, theta) with h_flow = h nu_settled / nu_flow; *_sd = "
    "1-sigma band from the full parameter covariance (linearised); err_* = v_model / v_DEM - 1 (signed).",
    "paper = mu(I), no slip (the default model); slip = mu(I) + Navier slip, one constant slip length ℓ fitted "
    "to the apparent slip; slip_proportional = mu(I) + Navier slip with ℓ = λ h_flow (one λ, i.e. one slip "
    "share u_slip/v_COM = 5λ/(2+5λ)) fitted to the same apparent slip with the same weights, each flow's "
    "theory with slip_length_d = λ h_flow / d; slip_first_layer = constant ℓ fitted to the first grain layer's "
    "velocity.",
    "Slip share: u_first_over_vcom = velocity of the lowest flowing bin / v_COM, u_app_over_vcom = bulk profile "
    "extrapolated to the base / v_COM, u_slip_over_vcom_constant_ell = 5 lambda / (2 + 5 lambda), lambda = "
    "ell / h_flow, what one constant slip length predicts; u_slip_over_vcom_proportional = the one share of "
    "slip_proportional.",
    "within_aim_<model>: |err| within the aim; the aims are tested with the slip model of the figures (the "
    "lower χ²/dof of the two slip laws fitted to the apparent slip, line below).",
]
AIM_SLIP_MODELS = (SLIP, SLIP_PROP)  # the slip laws fitted to the same slip velocity (the aims' candidates)


def calibration_check(cal: Calibration, cases: list[SteadyCase], in_fit=None, aim=AIM_REL) -> tuple[list, dict]:
    """Per steady group (seeds pooled): DEM v_COM against every model (rows) and the aims (summary dict).

    The aims: the model with slip (``cal.slip_model``, the slip law of the figures) reproduces the
    steady v_COM of every flow in the fit within ``aim`` (relative), and of every held-out flow
    within ``aim``.  The summary gives the largest |error| of every model
    (``fit_max_abs_err_<model>``, ``holdout_max_abs_err_<model>``), except that ``..._slip`` is the
    figures' slip model (the aims') and the constant-ℓ model ``slip`` is ``..._slip_constant``, and
    whether each slip law meets the aims (``fit_aim_met_<model>``, ``holdout_aim_met_<model>``).
    """
    import theory

    in_fit = [True] * len(cases) if in_fit is None else list(in_fit)
    chosen = getattr(cal, "slip_model", SLIP) or SLIP
    rows = []
    for gr, g in zip(group_rows(cases, in_fit), ensemble.group(cases, attrs_of=lambda c: c.attrs)):
        c0 = g[0]
        mh = float(np.mean([c.mass_h for c in g]))
        gg = float(c0.attrs.get("g", 9.81))
        v = ensemble.mean_sem([c.v_com_final for c in g])
        ts = [c.v_com_time_sem for c in g]
        tsem = float(math.sqrt(np.sum(np.square(ts))) / len(ts)) if np.all(np.isfinite(ts)) else float("nan")
        hf_d = mh / cal.nu / c0.d
        lam = cal.models[SLIP].params["slip_length_d"] / hf_d if SLIP in cal.models else float("nan")
        lam_p = cal.models[SLIP_PROP].params["slip_ratio"] if SLIP_PROP in cal.models else float("nan")
        r = {"scene": gr["scene"], "group": gr["group"], "h_d": c0.h_d, "theta": c0.theta, "in_fit": gr["in_fit"],
             "n_seeds": v["n"], "h_flow_d": hf_d, "v_com_dem_mean": v["mean"],
             "v_com_dem_sem": v["sem"], "v_com_dem_time_sem": tsem,
             "v_com_dem_resolved": 2 * v["sem"] if math.isfinite(v["sem"]) else float("nan"),
             "u_first_over_vcom": gr["u_first_over_vcom_mean"], "u_app_over_vcom": gr["u_app_over_vcom_mean"],
             "u_slip_over_vcom_constant_ell": 5 * lam / (2 + 5 * lam),
             "u_slip_over_vcom_proportional": slip_share(lam_p)}
        notes = []
        for name, m in cal.models.items():
            def fn(rh, c0=c0, mh=mh, gg=gg):
                return theory.steady_com_velocity(mh / rh.nu, c0.d, c0.theta, rh, gg)
            try:
                b = m.band(fn, mass_h=mh, d=c0.d)
                vm, sd = float(b.central), float(b.sd)
            except ValueError as exc:
                vm, sd = float("nan"), float("nan")
                notes.append(f"{name}: {exc}")
            r[f"v_model_{name}"] = vm
            r[f"v_model_{name}_sd"] = sd
            r[f"err_{name}"] = vm / v["mean"] - 1.0 if v["mean"] else float("nan")
        for name in AIM_SLIP_MODELS:
            e = r.get(f"err_{name}", float("nan"))
            r[f"within_aim_{name}"] = bool(abs(e) <= aim) if math.isfinite(e) else False
        if v["n"] < 2:
            notes.append("one seed: sem not resolved")
        r["note"] = "; ".join(notes)
        rows.append(r)
    fit_rows = [r for r in rows if r["in_fit"]]
    held = [r for r in rows if not r["in_fit"]]

    def worst(rs, key):
        vals = [abs(r[key]) for r in rs if key in r and math.isfinite(r[key])]
        return max(vals) if vals else float("nan")

    def met(rs, name):
        return bool(rs) and all(r.get(f"within_aim_{name}", False) for r in rs)

    summary = {"aim_rel": aim, "slip_model": chosen}
    for name in cal.models:
        summary[f"fit_max_abs_err_{name}"] = worst(fit_rows, f"err_{name}")
        summary[f"holdout_max_abs_err_{name}"] = worst(held, f"err_{name}")
    # "..._slip" = the figures' slip model (the aims); the constant-ℓ model "slip" is "..._slip_constant"
    summary.update({"fit_aim_met": met(fit_rows, chosen), "holdout_aim_met": (met(held, chosen) if held else None),
                    "n_fit_groups": len(fit_rows), "n_holdout_groups": len(held)})
    summary["fit_max_abs_err_slip"] = worst(fit_rows, f"err_{chosen}")
    summary["holdout_max_abs_err_slip"] = worst(held, f"err_{chosen}")
    summary["fit_max_abs_err_slip_constant"] = worst(fit_rows, f"err_{SLIP}")
    summary["holdout_max_abs_err_slip_constant"] = worst(held, f"err_{SLIP}")
    for name in AIM_SLIP_MODELS:
        if name in cal.models:
            summary[f"fit_aim_met_{name}"] = met(fit_rows, name)
            summary[f"holdout_aim_met_{name}"] = met(held, name) if held else None
    return rows, summary


def _slip_text(name) -> str:
    return {SLIP: "constant ℓ", SLIP_PROP: "ℓ ∝ h_flow"}.get(name, name)


def check_summary_lines(summary: dict) -> list[str]:
    """The Aim 1 / Aim 2 lines of the calibration check (the slip model of the figures, then the others)."""
    a = 100 * summary["aim_rel"]
    chosen = summary.get("slip_model", SLIP)
    others = [n for n in AIM_SLIP_MODELS if n != chosen and f"fit_max_abs_err_{n}" in summary]

    def model_err(prefix, n):
        # "<prefix>_max_abs_err_slip" is the figures' slip model; the constant-ℓ model is "..._slip_constant"
        return summary[f"{prefix}_max_abs_err_slip_constant" if n == SLIP else f"{prefix}_max_abs_err_{n}"]

    def errs(prefix):
        txt = (f"largest |error| {100 * summary[f'{prefix}_max_abs_err_slip']:.1f} % with slip "
               f"({chosen}, {_slip_text(chosen)}, the figures' slip model)")
        for n in others:
            txt += f", {100 * model_err(prefix, n):.1f} % with {n} ({_slip_text(n)})"
        return txt + f", {100 * summary[f'{prefix}_max_abs_err_paper']:.1f} % without."

    def other_met(prefix):
        parts = []
        own = summary.get(f"{prefix}_aim_met")
        for n in others:
            m = summary.get(f"{prefix}_aim_met_{n}")
            if m is not None:
                parts.append(f"{n} ({_slip_text(n)}) would have {'met' if m else 'missed'} it"
                             + (" too" if m == own else ""))
        return (" (" + "; ".join(parts) + ")") if parts else ""

    lines = [f"Aim 1 (flows in the fit, model with slip within {a:g} %): "
             + ("met" if summary["fit_aim_met"] else "missed") + other_met("fit") + "; " + errs("fit")]
    if summary["holdout_aim_met"] is None:
        lines.append(f"Aim 2 (a flow the calibration has not seen, within {a:g} %): not tested, no held-out flow "
                     "(add a scene named `steady_holdout`).")
    else:
        lines.append(f"Aim 2 (held-out flows, model with slip within {a:g} %): "
                     + ("met" if summary["holdout_aim_met"] else "missed") + other_met("holdout") + "; "
                     + errs("holdout"))
    return lines


def slip_lines(cal: Calibration) -> list[str]:
    """The slip-law lines of the calibration check's notes: both laws, their constancy tests and the choice."""
    out = []
    sv = cal.slip.get("slip_velocity", SLIP_VELOCITY)
    if SLIP in cal.models:
        m = cal.models[SLIP]
        out.append(f"Slip law 1, constant slip length ({sv} slip velocity): ℓ = {m.params['slip_length_d']:.3g} "
                   f"± {m.errors['slip_length_d']:.2g} d; {cal.slip.get('verdict', '')}.")
    if SLIP_PROP in cal.models:
        m = cal.models[SLIP_PROP]
        sh, she = m.slip_share
        out.append(f"Slip law 2, slip length ∝ flowing thickness ({sv} slip velocity): λ = ℓ/h_flow = "
                   f"{m.params['slip_ratio']:.4g} ± {m.errors['slip_ratio']:.2g} (slip share u_slip/v_COM = "
                   f"{sh:.3g} ± {she:.2g}); {cal.slip.get('verdict_proportional', '')}.")
    ch = cal.slip_model_choice or {}
    if ch:
        out.append(f"Slip model of the figures (Figure 3 'slip' column, the aims above): {cal.slip_model}, "
                   f"{ch.get('reason', '')}.")
    return out


# ----------------------------------------------------------------------------- files
def measure_files(pairs, **kw) -> list[SteadyCase]:
    """measure_case for a list of (com.h5, profiles.h5) paths."""
    from analysis.post.h5io import read

    cases = []
    for com_path, prof_path in pairs:
        com, com_attrs = read(com_path)
        prof, attrs = read(prof_path)
        cases.append(measure_case(com, prof, attrs, com_attrs=com_attrs, **kw))
    return cases


def calibrate_files(pairs, in_fit=None, slip_velocity=SLIP_VELOCITY, **kw) -> tuple[Calibration, list[SteadyCase]]:
    """Calibrate from a list of (com.h5, profiles.h5) paths (``in_fit``: hold-out flags, default all fitted)."""
    cases = measure_files(pairs, **kw)
    return calibrate(cases, in_fit=in_fit, slip_velocity=slip_velocity), cases


def load_rheology(path, model=PAPER, h_flow=None, d=None):
    """theory.Rheology of one model (default: the paper's law, no slip) from a ``rheology.json``.

    ``model="slip_proportional"`` (slip length proportional to the flowing thickness) needs the case's
    flowing thickness ``h_flow`` [m]: slip_length_d = lambda h_flow / d, with ``d`` [m] (default: the
    grain size of the calibration, ``settings.d`` of the file).  The other models ignore h_flow.
    """
    import json

    from analysis.science.models import load_model

    m = load_model(path, model)
    if m.needs_thickness and d is None:
        with open(path) as fh:
            d = json.load(fh).get("settings", {}).get("d")
    return m.rheology_at(h_flow, d)
