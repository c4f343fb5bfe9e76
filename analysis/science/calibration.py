"""Calibration of the mu(I) rheology (Eqs. 3-5) from steady DEM flows on the slope.

For each steady case (one angle theta, one thickness h):

1. *Steady window.*  The profile snapshots used are those after the time ``t_start`` from
   which v_COM stays within ``tol`` (relative) of its final value (the mean of v_COM over the
   last ``final_window_s``); at least ``min_snapshots`` snapshots are kept.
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
   higher than ``n_base`` diameters above the base.  Excluded because (top) N -> 0 there, so
   I is dominated by noise and the dilute surface layer is not a dense flow obeying a local
   rheology; (base) the rough base orders the first grain layers, the DEM has a non-zero slip
   velocity there, and the derivative window would straddle the boundary.  With the default
   5-bin (2 d either side) derivative window, 3 d on each side keeps every window inside
   the material.  The flowing free surface is where the time-averaged nu crosses half its
   bulk value.

Fit of Eq. 5: per case the bulk-mean inertial number I_k is computed for each snapshot;
its time mean and standard error (snapshots are ~1 s apart) give one point
(I_k +- sigma_k, mu_k = tan theta_k).  The noise is in I (mu is set by the angle), so the
model is fitted as  I = (mu - mu0) / beta  (scipy.optimize.curve_fit, absolute sigma);
the standard errors are inflated by sqrt(chi^2/dof) when that exceeds 1 (scatter larger
than the time noise, e.g. thickness effects that a local law does not have).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import optimize

# Defaults (documented in the module docstring and in rheology.json).
N_TOP_D = 3.0
N_BASE_D = 3.0
WINDOW_BINS = 5
STEADY_TOL = 0.05
MIN_SNAPSHOTS = 3


# ----------------------------------------------------------------------------- helpers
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

    def summary(self) -> dict:
        return {"case": self.case, "theta": self.theta, "h": self.h, "h_d": self.h_d,
                "mu": math.tan(math.radians(self.theta)), "I_mean": self.I_mean, "I_err": self.I_err,
                "nu_mean": self.nu_mean, "nu_err": self.nu_err, "t_start": self.t_start,
                "n_snapshots": self.n_snapshots, "n_bulk_bins": int(np.sum(self.bulk)),
                "v_com_final": self.v_com_final,
                "v_base_bin": float(self.v[np.nonzero(self.nu > 0)[0][-1]]),
                "v_bulk_bottom": float(self.v[np.nonzero(self.bulk)[0][-1]]),
                "I_bulk_min": float(np.nanmin(self.I[self.bulk])), "I_bulk_max": float(np.nanmax(self.I[self.bulk]))}


def measure_case(com, profiles, attrs, n_top=N_TOP_D, n_base=N_BASE_D, window=WINDOW_BINS,
                 tol=STEADY_TOL, min_snapshots=MIN_SNAPSHOTS) -> SteadyCase:
    """Bulk rheology of one steady case from loaded ``com.h5`` and ``profiles.h5`` datasets.

    ``attrs`` are the profiles file attributes (theta [deg], h [m], d [m], rho_p, g, bin_height).
    """
    theta = float(attrs["theta"])
    h = float(attrs["h"])
    d = float(attrs["d"])
    rho_p = float(attrs["rho_p"])
    g = float(attrs["g"])
    dy = float(attrs.get("bin_height", np.median(np.diff(profiles["y"]))))
    y = np.asarray(profiles["y"], float)
    win = attrs.get("steady_window_s")
    t0 = steady_start(com["time"], com["v_com"], tol=tol,
                      final_window_s=float(win) if win not in (None, "none") else None)
    idx = select_snapshots(profiles["time"], t0, min_snapshots)
    vx = np.asarray(profiles["vx"], float)[idx]
    nus = np.asarray(profiles["solid_fraction"], float)[idx]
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
    I_err = float(np.std(Ik, ddof=1) / math.sqrt(ns)) if ns > 1 else float("nan")
    nu_err = float(np.std(nk, ddof=1) / math.sqrt(ns)) if ns > 1 else float("nan")
    sel = np.asarray(com["time"]) >= t0
    return SteadyCase(
        case=str(attrs.get("case", "")), theta=theta, h=h, h_d=float(attrs.get("h_d", h / d)), d=d,
        t_start=float(t0), n_snapshots=int(ns), y=y, v=v, nu=nu, gamma_dot=gd, N=N, tau=tau, I=I, mu=mu,
        bulk=bulk, y_top=y_top, I_mean=float(np.mean(Ik)), I_err=I_err, nu_mean=float(np.mean(nk)),
        nu_err=nu_err, v_com_final=float(np.mean(np.asarray(com["v_com"])[sel])), attrs=dict(attrs),
        options={"n_top_d": float(n_top), "n_base_d": float(n_base), "window_bins": int(window),
                 "steady_tol": float(tol), "min_snapshots": int(min_snapshots)},
    )


# ----------------------------------------------------------------------------- fits
def _inflate(cov, chi2, dof):
    s = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return cov * s


def fit_linear(I, mu, sigma_I=None) -> dict:
    """Eq. 5, mu = mu0 + beta I, fitted as I = (mu - mu0)/beta (noise in I).

    Returns mu0, beta, their standard errors and covariance, chi2, dof.  With ``sigma_I``
    the errors are absolute and inflated by chi2/dof when that exceeds 1; without it they
    come from the residual scatter.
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
    err = np.sqrt(np.diag(cov))
    return {"mu0": float(p[0]), "beta": float(p[1]), "mu0_err": float(err[0]), "beta_err": float(err[1]),
            "cov": cov.tolist(), "chi2": chi2, "dof": int(dof), "n_points": int(I.size)}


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
    best, start, cur = (0, 0), None, None
    for i, gflag in enumerate(np.append(good, False)):
        if gflag and start is None:
            start = i
        if not gflag and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    return float(Ig[best[0]]), float(Ig[best[1] - 1])


@dataclass
class Calibration:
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

    def to_json(self) -> dict:
        out = asdict(self)
        out["angles_deg"] = sorted({c["theta"] for c in self.cases})
        out["thicknesses_d"] = sorted({c["h_d"] for c in self.cases})
        out["thicknesses_m"] = sorted({round(c["h"], 6) for c in self.cases})
        out["linear_range_I"] = list(self.linear_range_I)
        return out

    def rheology(self):
        from theory import Rheology

        return Rheology(mu0=self.mu0, beta=self.beta, nu=self.nu)


def calibrate(cases: list[SteadyCase], tol_linear=0.01) -> Calibration:
    """Fit Eq. 5 (per-case bulk means), nu (bulk mean) and the saturating law (all bulk bins)."""
    if len(cases) < 2:
        raise ValueError(f"need steady cases at >= 2 angles, got {len(cases)}")
    mu = np.array([math.tan(math.radians(c.theta)) for c in cases])
    I = np.array([c.I_mean for c in cases])
    sI = np.array([c.I_err for c in cases])
    if not np.all(np.isfinite(sI) & (sI > 0)):
        sI = None
    lin = fit_linear(I, mu, sI)
    # nu: mean of the per-case bulk means; error = scatter between cases or time error, larger
    nus = np.array([c.nu_mean for c in cases])
    nerr = np.array([c.nu_err for c in cases])
    nu = float(np.mean(nus))
    nu_err = float(max(np.std(nus, ddof=1) / math.sqrt(nus.size) if nus.size > 1 else 0.0,
                       math.sqrt(np.nansum(nerr**2)) / nus.size))
    Ib = np.concatenate([c.I[c.bulk] for c in cases])
    mub = np.concatenate([c.mu[c.bulk] for c in cases])
    sat = fit_saturating(Ib, mub)
    rng = linear_range(lin, sat, tol=tol_linear)
    a = cases[0].attrs
    opts = cases[0].options or {"n_top_d": N_TOP_D, "n_base_d": N_BASE_D, "window_bins": WINDOW_BINS,
                                "steady_tol": STEADY_TOL, "min_snapshots": MIN_SNAPSHOTS}
    settings = {**opts, "linear_tol_mu": tol_linear,
                "I_range_data": [float(np.nanmin(Ib)), float(np.nanmax(Ib))],
                "scene": str(a.get("scene", "")), "fidelity": str(a.get("fidelity", "")),
                "E": float(a["E"]) if "E" in a else None, "dt_factor": float(a["dt_factor"]) if "dt_factor" in a else None,
                "d": float(a.get("d", float("nan"))), "rho_p": float(a.get("rho_p", float("nan"))),
                "lammps_version": str(a.get("lammps_version", ""))}
    return Calibration(mu0=lin["mu0"], beta=lin["beta"], nu=nu, mu0_err=lin["mu0_err"], beta_err=lin["beta_err"],
                       nu_err=nu_err, linear=lin, saturating=sat, linear_range_I=rng,
                       cases=[c.summary() for c in cases], settings=settings)


def calibrate_files(pairs, **kw) -> tuple[Calibration, list[SteadyCase]]:
    """Calibrate from a list of (com.h5, profiles.h5) paths."""
    from analysis.post.h5io import read

    cases = []
    for com_path, prof_path in pairs:
        com, _ = read(com_path)
        prof, attrs = read(prof_path)
        cases.append(measure_case(com, prof, attrs, **kw))
    return calibrate(cases), cases


def load_rheology(path):
    """theory.Rheology from a ``rheology.json`` written by the calibrate rule."""
    import json

    from theory import Rheology

    with open(path) as fh:
        r = json.load(fh)
    return Rheology(mu0=float(r["mu0"]), beta=float(r["beta"]), nu=float(r["nu"]))
