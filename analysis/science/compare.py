"""DEM against theory on the slope: v_COM against Eq. 11, the full series and the slip model
(Figure 3's errors), and the case's inputs to the theory (h_flow, the case's rheology).

Its siblings compare the rest of a run: ``compare_runout`` the foot of the slope and the distance
on the flat plane (Eqs. 12, 18, 19, 25 and the numerical solver), ``compare_flat`` the depth
profiles on the flat plane (Eq. 16 and the solver, Figure 4); ``startup`` the start-up friction.

Every function takes arrays loaded from ``com.h5`` / ``profiles.h5`` (``analysis.post.h5io.read``),
their attributes and a model (``analysis.science.models.Model``, or a bare ``theory.Rheology``).
Theory is evaluated on the flowing thickness h_flow = h nu_settled / nu of the model
(``models.flowing_thickness``: the mass of the DEM layer at the model's solid fraction), the grain
size ``attrs["d"]`` [m], ``attrs["theta"]`` [deg] and ``attrs["g"]``.

Error of v_COM over a time window W (Figure 3's table):

    err_W = sum_{t_i in W} |v_DEM(t_i) - v_th(t_i)| / sum_{t_i in W} |v_th(t_i)|,

the relative mean absolute error (mean absolute difference over the mean theory speed, samples
equally spaced in time), so a DEM curve equal to 1.05 x theory gives 0.05.  The windows are
[0, T], [T, 3T] and [3T, t_end], with T = T_1 the acceleration time (Eq. 11) of the model the
column compares with (the paper's law for ``eq11`` and ``series``, the slip law for ``slip``: T
depends on the rheology).  Columns are named ``err_<model>_<window>``, e.g. ``err_eq11_0_T``,
``err_series_T_3T``, ``err_slip_3T_end``.  A window the run does not reach (t_end < its start, or
fewer than 2 samples) is NaN with a note saying so, never 0; a window cut short by the end of the
run is computed over what there is and the note says so.  ``bias_<model>_3T_end`` is the signed
ratio of the time means over [3T, end] minus 1.

Slip models: the ``slip`` column is the slip model handed in as ``slip`` (Figure 3: the slip law
with the lower chi^2/dof in the calibration, ``figure_slip_model`` of rheology.json); every slip
law can also be compared under its own column (``extra``: ``slip_const`` = one constant slip
length, ``slip_prop`` = slip length proportional to the flowing thickness, whose theory gets
slip_length_d = lambda h_flow / d for each case, ``case_rheology``).

Start-up friction (Figure 3's ``fig3_startup`` table): ``analysis.science.startup``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

import theory
from analysis.post.h5io import STAGE_SLOPE
from analysis.science import ensemble
from analysis.science.models import Model, flowing_thickness

FULL_MODES = 50
WINDOWS = (("0_T", 0.0, 1.0), ("T_3T", 1.0, 3.0), ("3T_end", 3.0, math.inf))
WINDOW_LABELS = {"0_T": "[0, T]", "T_3T": "[T, 3T]", "3T_end": "[3T, end]"}
ERROR_MODELS = ("eq11", "series", "slip")
EXTRA_MODELS = ("slip_const", "slip_prop")  # every slip law under its own column (module docstring)
ERROR_DEFINITION = ("err_<model>_<window> = sum |v_DEM - v_th| / sum |v_th| over the samples of the window "
                    "(relative mean absolute error of v_COM); windows [0, T], [T, 3T], [3T, end] with T = T_1 of "
                    "the model compared (paper's law for eq11 and series, slip law for slip); NaN = window not "
                    "reached by the run")


def _f(attrs, key, default=None):
    v = attrs.get(key, default)
    if v is None or (isinstance(v, str) and v == "none"):
        return None
    return float(v)


def _rh(model):
    return model.rheology() if isinstance(model, Model) else model


def case_rheology(model, attrs):
    """theory.Rheology of ``model`` for the case in ``attrs``: its slip length at the case's h_flow.

    A bare theory.Rheology is returned as is; a Model with the proportional slip law gets
    slip_length_d = lambda h_flow / d with h_flow = flowing_thickness(attrs, nu) (``Model.rheology_at``).
    """
    if not isinstance(model, Model):
        return model
    return model.rheology_at(flowing_thickness(attrs, model.params["nu"]), _f(attrs, "d"))


def relative_error(v_dem, v_th) -> float:
    """||v_dem - v_th||_2 / ||v_th||_2 (NaN if the theory curve is identically zero)."""
    a = np.asarray(v_dem, float)
    b = np.asarray(v_th, float)
    nb = float(np.sqrt(np.sum(b * b)))
    return float(np.sqrt(np.sum((a - b) ** 2)) / nb) if nb > 0 else float("nan")


def rel_mae(v_dem, v_th) -> float:
    """sum |v_dem - v_th| / sum |v_th| (NaN if empty or if the theory is identically zero)."""
    a = np.asarray(v_dem, float)
    b = np.asarray(v_th, float)
    nb = float(np.sum(np.abs(b)))
    return float(np.sum(np.abs(a - b)) / nb) if a.size and nb > 0 else float("nan")


def bias(v_dem, v_th) -> float:
    """mean(v_dem) / mean(v_th) - 1 (signed)."""
    if np.size(v_th) == 0:
        return float("nan")
    mb = float(np.mean(v_th))
    return float(np.mean(v_dem) / mb - 1.0) if mb != 0 else float("nan")


def theory_thickness(attrs, rh) -> float:
    """The thickness handed to the theory: h_flow at the model's nu (module docstring)."""
    return flowing_thickness(attrs, _rh(rh).nu)


def theory_com_velocity(t, attrs, rh, n_modes=1) -> np.ndarray:
    """Eq. 11 (n_modes = 1) or the full series' depth average for the case in ``attrs`` (on h_flow)."""
    r = case_rheology(rh, attrs)
    return np.asarray(theory.com_velocity(np.asarray(t, float), theory_thickness(attrs, r), _f(attrs, "d"),
                                          _f(attrs, "theta"), r, g=_f(attrs, "g", 9.81), n_modes=n_modes))


def slope_part(com) -> np.ndarray:
    """Boolean mask of the slope stage samples."""
    s = np.asarray(com["stage"])
    return s == STAGE_SLOPE


def window_masks(t, T) -> dict:
    """{window name: (mask, note)} for [0, T], [T, 3T], [3T, end] (module docstring)."""
    t = np.asarray(t, float)
    out = {}
    t_end = float(t[-1]) if t.size else 0.0
    for name, a, b in WINDOWS:
        lo, hi = a * T, b * T
        m = (t >= lo) & ((t < hi) if math.isfinite(hi) else np.ones(t.shape, bool))
        note = ""
        label = WINDOW_LABELS[name]
        if not math.isfinite(T):
            m[:] = False
            note = f"window {label}: no T"
        elif np.sum(m) < 2:
            m[:] = False
            note = f"window {label} empty: run ends at {t_end:.3g} s < {lo:.3g} s (NaN)"
        elif math.isfinite(hi) and t_end < hi:
            note = f"window {label} cut at t_end = {t_end:.3g} s < {hi:.3g} s"
        out[name] = (m, note)
    return out


def window_errors(t, v_dem, v_th, T, label) -> tuple[dict, list]:
    """``err_<label>_<window>`` for the three windows and ``bias_<label>_3T_end``; notes for empty/cut windows."""
    out, notes = {}, []
    for name, (m, note) in window_masks(t, T).items():
        out[f"err_{label}_{name}"] = rel_mae(np.asarray(v_dem)[m], np.asarray(v_th)[m]) if m.any() else float("nan")
        if note:
            notes.append(f"{label} {note}")
        if name == "3T_end":
            out[f"bias_{label}_3T_end"] = bias(np.asarray(v_dem)[m], np.asarray(v_th)[m]) if m.any() else float("nan")
    return out, notes


def fit_one_mode(t, v, v_inf0=None, T0=None) -> dict:
    """Fit v(t) = v_inf (1 - exp(-t/T)) with free v_inf [m/s] and T [s] (least squares).

    The shape of Eq. 11; with several seeds it gives one (v_inf, T) per seed for the ensemble
    table.  Returns v_inf_fit, T_fit and their least-squares standard errors (NaN if the fit fails).
    """
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    nan = float("nan")
    if t.size < 3 or not np.any(v > 0):
        return {"v_inf_fit": nan, "T_fit": nan, "v_inf_fit_err": nan, "T_fit_err": nan}
    if v_inf0 is None or not math.isfinite(v_inf0) or v_inf0 <= 0:
        v_inf0 = float(np.max(v))
    if T0 is None or not math.isfinite(T0) or T0 <= 0:
        i = int(np.argmax(v >= (1 - math.exp(-1)) * v_inf0))
        T0 = float(max(t[i], t[1] - t[0]))
    try:
        p, cov = optimize.curve_fit(lambda tt, a, T: a * -np.expm1(-tt / T), t, v, p0=[v_inf0, T0],
                                    bounds=([0.0, 1e-6], [np.inf, np.inf]), maxfev=20000)
        e = np.sqrt(np.diag(cov))
    except (RuntimeError, ValueError):
        return {"v_inf_fit": nan, "T_fit": nan, "v_inf_fit_err": nan, "T_fit_err": nan}
    return {"v_inf_fit": float(p[0]), "T_fit": float(p[1]), "v_inf_fit_err": float(e[0]), "T_fit_err": float(e[1])}


def com_velocity_errors(com, attrs, rh, n_full=FULL_MODES, slip=None, extra=None) -> dict:
    """v_COM(t) on the slope against Eq. 11 and the full series (paper's law ``rh``) and the
    full series of the slip law ``slip`` (optional), over the windows of the module docstring.

    ``extra``: {column label: model} of further models (e.g. ``EXTRA_MODELS``), each compared with its
    full series and its own T: ``err_<label>_<window>``, ``bias_<label>_3T_end``, ``T_<label>``,
    ``v_inf_<label>``, curve ``v_<label>``.

    Returns the curves (``t``, ``v_dem``, ``v_eq11``, ``v_series`` (alias ``v_full``), ``v_slip``),
    T and v_inf of each model (``T``, ``v_inf``, ``T_slip``, ``v_inf_slip``), the error columns,
    the one-mode fit of the DEM curve (``v_inf_fit``, ``T_fit``) and a ``note``.  If
    theta <= atan(mu0) the theory predicts no flow: curves are zero and errors NaN, with the
    note saying so.
    """
    m = slope_part(com)
    t = np.asarray(com["time"], float)[m]
    t = t - t[0]
    v = np.asarray(com["v_com"], float)[m]
    rp = _rh(rh)
    out = {"case": str(attrs.get("case", "")), "group": ensemble.group_name(attrs.get("case", "")),
           "scene": str(attrs.get("scene", "")), "seed": attrs.get("seed"),
           "h": _f(attrs, "h"), "h_d": _f(attrs, "h_d"), "theta": _f(attrs, "theta"),
           "h_flow": theory_thickness(attrs, rp), "t": t, "v_dem": v, "t_end": float(t[-1])}
    notes = []
    more = EXTRA_MODELS + tuple(k for k in (extra or {}) if k not in EXTRA_MODELS + ERROR_MODELS)
    nan_cols = {f"err_{k}_{w}": float("nan") for k in ERROR_MODELS + more for w, _, _ in WINDOWS}
    nan_cols.update({f"bias_{k}_3T_end": float("nan") for k in ERROR_MODELS + more})
    nan_cols.update({f"{q}_{k}": float("nan") for k in more for q in ("T", "v_inf")})
    nan_cols["slip_length_d_slip"] = float("nan")
    nan_cols.update({f"{q}_fit_{k}": float("nan") for k in ("series", "slip") + more for q in ("T", "v_inf")})
    out.update(nan_cols)
    g, d, th = _f(attrs, "g", 9.81), _f(attrs, "d"), out["theta"]
    z = np.zeros_like(t)
    try:
        v1 = theory_com_velocity(t, attrs, rp, 1)
        vf = theory_com_velocity(t, attrs, rp, n_full)
        T = float(theory.acceleration_time(out["h_flow"], d, th, rp, g))
        vinf = float(theory.steady_com_velocity(out["h_flow"], d, th, rp, g))
    except ValueError as exc:
        out.update(v_eq11=z, v_full=z, v_series=z, v_slip=z, T=float("nan"), v_inf=0.0, T_slip=float("nan"),
                   v_inf_slip=float("nan"), h_flow_slip=float("nan"), t_end_over_T=float("nan"),
                   note=f"theory: {exc}")
        out.update(fit_one_mode(t, v))
        out.update(_dem_summary(t, v))
        return out
    out.update(v_eq11=v1, v_full=vf, v_series=vf, T=T, v_inf=vinf, t_end_over_T=float(t[-1] / T))
    for label, curve in (("eq11", v1), ("series", vf)):
        e, n = window_errors(t, v, curve, T, label)
        out.update(e)
        notes += n
    out.update(v_slip=np.full_like(t, np.nan), T_slip=float("nan"), v_inf_slip=float("nan"), h_flow_slip=float("nan"))
    if slip is not None:
        try:
            vs, Ts, vis, hs = _slip_curve(t, attrs, slip, n_full)
            out.update(v_slip=vs, T_slip=Ts, v_inf_slip=vis, h_flow_slip=hs,
                       slip_length_d_slip=float(case_rheology(slip, attrs).slip_length_d))
            e, n = window_errors(t, v, vs, Ts, "slip")
            out.update(e)
            notes += n
        except ValueError as exc:
            notes.append(f"slip theory: {exc}")
    else:
        notes.append("no slip model given")
    for label, model in (extra or {}).items():
        try:
            vs, Ts, vis, _ = _slip_curve(t, attrs, model, n_full)
            out.update({f"v_{label}": vs, f"T_{label}": Ts, f"v_inf_{label}": vis})
            e, _n = window_errors(t, v, vs, Ts, label)  # the window notes are those of the slip column
            out.update(e)
        except ValueError as exc:
            notes.append(f"{label} theory: {exc}")
    out.update(fit_one_mode(t, v, vinf, T))
    out.update(theory_one_mode_fits(t, {"series": vf, "slip": out["v_slip"],
                                        **{k: out.get(f"v_{k}") for k in more}}))
    out.update(_dem_summary(t, v))
    if abs(out["v_dem_late_mean"]) < 0.01 * max(vinf, 1e-12):
        notes.insert(0, "DEM layer does not flow (below its h_stop at this angle); theory does")
    out["note"] = "; ".join(dict.fromkeys(notes))
    return out


def theory_one_mode_fits(t, curves: dict) -> dict:
    """``T_fit_<label>``, ``v_inf_fit_<label>``: the DEM's estimator (``fit_one_mode``, free v_inf and T)
    applied to each theory curve sampled at the DEM's times ``t``, so that a scaling of T_fit is
    compared with the same estimator of the theory (not with its T_1).  NaN for a missing curve."""
    out = {}
    for label, v in curves.items():
        nan = float("nan")
        if v is None or not np.all(np.isfinite(np.asarray(v, float))):
            out[f"T_fit_{label}"], out[f"v_inf_fit_{label}"] = nan, nan
            continue
        f = fit_one_mode(t, v)
        out[f"T_fit_{label}"], out[f"v_inf_fit_{label}"] = f["T_fit"], f["v_inf_fit"]
    return out


def _slip_curve(t, attrs, model, n_full):
    """(v_COM(t), T_1, v_inf, h_flow) of the full series of ``model`` for the case in ``attrs``."""
    rs = case_rheology(model, attrs)
    d, th, g = _f(attrs, "d"), _f(attrs, "theta"), _f(attrs, "g", 9.81)
    hs = theory_thickness(attrs, rs)
    vs = np.asarray(theory.com_velocity(t, hs, d, th, rs, g=g, n_modes=n_full))
    Ts = float(theory.acceleration_time(hs, d, th, rs, g))
    return vs, Ts, float(theory.steady_com_velocity(hs, d, th, rs, g)), hs


def _dem_summary(t, v) -> dict:
    late = t >= 0.5 * t[-1]
    return {"v_dem_late_mean": float(np.mean(v[late])), "v_dem_end": float(np.mean(v[-max(1, v.size // 20):]))}


ERROR_COLUMNS = (("scene", "group", "case", "seed", "h_d", "h", "h_flow", "theta", "t_end", "T", "T_slip",
                  "t_end_over_T", "v_inf", "v_inf_slip", "slip_length_d_slip")
                 + tuple(f"{q}_{k}" for k in EXTRA_MODELS for q in ("T", "v_inf"))
                 + ("v_inf_fit", "v_inf_fit_err", "T_fit", "T_fit_err", "v_dem_end")
                 + tuple(f"{q}_fit_{k}" for k in ("series", "slip") + EXTRA_MODELS for q in ("T", "v_inf"))
                 + tuple(f"err_{k}_{w}" for k in ERROR_MODELS + EXTRA_MODELS for w, _, _ in WINDOWS)
                 + tuple(f"bias_{k}_3T_end" for k in ERROR_MODELS + EXTRA_MODELS) + ("note",))


def error_table(rows: list[dict]) -> list[dict]:
    """The scalar columns of ``com_velocity_errors`` results (for CSV/Markdown), one row per case (seed)."""
    return [{k: r.get(k) for k in ERROR_COLUMNS} for r in rows]
