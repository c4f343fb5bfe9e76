"""Figure 5 paired: the flat-plane model started from each DEM case's own exit state.

The slope phase and the flat plane are tested apart.  The DEM leaves the slope with its own
exit v_COM (``switch_v_com``, the exact state at the switch step) and energy (``switch_ke``, total
kinetic energy per unit mass, fluctuations included); the flat-plane model (Eq. 18 and the
numerical solver ``theory.solve_flat``, paper's law: the flat-plane theory has no basal slip)
is started from an exit profile with that v_COM, so that

    flat error  = L_flat(DEM) / L_flat(model from the DEM's exit state) - 1

holds the flat-plane error alone, and the slope-phase error is a separate column,

    slope error = eps(DEM) / eps(exact theory of the slope, from rest) - 1,

with the exact slope theory of ``exact.series_exit`` (full series, the figures' slip law).

Exit profile (``paired_source``):

* ``DEM profile``: the profile of the switch step itself (``profiles.h5``'s ``switch_*`` datasets, which
  the flow deck writes at that step: ``dem_exit_profile``; a file without them falls back to the
  periodic snapshot nearest the switch, and ``paired_source`` says how far from it), depth mapped onto
  h_flow (``compare_flat.exit_profile``), clipped at 0, v = 0 at the base (the no-slip flat-plane theory), scaled so
  that its depth mean is the DEM's exit v_COM (``paired_scale`` = that factor);
* ``theory shape``: without profiles (the runout scenes write none), the exit profile of the exact
  slope theory for the same case (the figures' slip law: the calibrated description of the DEM's
  slipping base), scaled to the DEM's exit v_COM (v = 0 at the base, as the flat-plane model has
  it): the pairing is then exact in v_COM and assumes the shape.  The paper's law's shape (no slip,
  more sheared) is the alternative (``paired_solver_L_flat_alt_shape``, ``paired_alt_source``);
  ``paired_shape_spread`` = alternative / paired - 1 is the part of the flat error the unknown shape
  leaves open.  A negative ``fluctuation_share`` flags a shape holding more mean-flow energy than the
  DEM's whole exit energy: the DEM's profile is flatter than that shape.

Mean-flow energy eps_mean_flow = (1/2h) int v_s^2 dy of that profile: measured with a DEM profile,
the theory shape's value otherwise (its lower bound is v_COM^2 / 2, a plug).  Exit inertial number
(Eq. 4 for the exit flow): I_exit = (5/2) v_exit d / (h_flow^{3/2} sqrt(nu g cos theta)), the
uniform I of a Bagnold profile carrying the DEM's exit v_COM (for v = v_top [1 - (y/h)^{3/2}],
I = |dv/dy| d / sqrt(N / rho_p) with N = nu rho_p g cos theta y is the same at every depth).
"""
from __future__ import annotations

import math

import numpy as np

import theory
from analysis.post import h5io
from analysis.science import compare, compare_flat, compare_runout, exact
from analysis.science.models import as_model, flowing_thickness, mass_thickness

N_NODES = 200


def exit_inertial_number(v_exit, h_flow, d, theta, nu, g=9.81) -> float:
    """I_exit = (5/2) v_exit d / (h_flow^{3/2} sqrt(nu g cos theta)) (module docstring)."""
    return float(2.5 * v_exit * d / (h_flow**1.5 * math.sqrt(nu * g * math.cos(math.radians(theta)))))


def flat_from_profile(y, v_s, h, d, rh: theory.Rheology, g=9.81, n_nodes=N_NODES) -> dict:
    """Eq. 18 and the solver from an exit profile v_s(y) on depths y in [0, h] [m] (no basal slip).

    eq18: (1/h) int_0^h layer_distance(v_s(y)) dy, each depth following Eq. 16 with
    Tbar = C(0) h^{3/2} / (kappa_1^2 sqrt(g) d) and locking (Eq. 17); solver: ``theory.solve_flat``.
    Returns eq18, solver_L_flat, solver_t_stop [s], eps_mean_flow [J/kg], v_mean [m/s].
    """
    y = np.asarray(y, float)
    v = np.maximum(np.asarray(v_s, float), 0.0)
    Tb = float(theory.C_coefficient(0.0, rh)) * h**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(g) * d)
    r0 = theory.Rheology(mu0=rh.mu0, beta=rh.beta, nu=rh.nu)
    eq18 = float(np.trapezoid(np.asarray(theory.layer_distance(v, Tb, rh.mu0, g)), y) / h)
    grid = theory.solver.make_grid(h, n_nodes).y
    v0 = np.maximum(np.interp(grid, y, v), 0.0)
    v0[-1] = 0.0
    fs = theory.solve_flat(v0, h, d, r0, g, n_nodes=n_nodes)
    return {"eq18": eq18, "solver_L_flat": float(fs.L_com), "solver_t_stop": float(fs.t_stop),
            "eps_mean_flow": float(0.5 * np.trapezoid(v * v, y) / h), "v_mean": float(np.trapezoid(v, y) / h)}


def dem_exit_profile(prof, attrs, t_switch, h_flow) -> dict:
    """The DEM's exit profile on theory depths [0, h_flow] (``compare_flat.exit_profile``'s keys, and
    ``switch_step``: True when it is the profile of the switch step itself).

    ``prof``: the datasets of the case's ``profiles.h5``.  The profile of the switch step
    (``h5io.switch_profile``) when the file has one; otherwise the periodic snapshot nearest
    ``t_switch`` [s] (files written before the deck recorded the switch step)."""
    sw = h5io.switch_profile(prof)
    if sw is None:
        return {**compare_flat.exit_profile(prof, attrs, t_switch, h_flow), "switch_step": False}
    one = {"time": np.array([sw["time"]]), "y": sw["y"], "vx": sw["vx"][None, :],
           "solid_fraction": sw["solid_fraction"][None, :]}
    return {**compare_flat.exit_profile(one, attrs, t_switch, h_flow), "switch_step": True}


def _scaled(y, v, target_mean, h):
    v = np.maximum(np.asarray(v, float), 0.0)
    m = float(np.trapezoid(v, y) / h)
    if not m > 0:
        raise ValueError("exit profile without flow")
    return v * (target_mean / m), target_mean / m


def paired_runout(com, attrs, paper, slope_model=None, prof=None, form=None) -> dict:
    """The paired columns of one case (module docstring): paired_* , flat_error_*, slope_error_*, I_exit.

    ``paper``: the paper model (flat plane); ``slope_model``: the law of the exact slope theory
    (default: ``paper``); ``prof``: profiles.h5 datasets of the case (None: theory shape).
    """
    return paired_from_exit(compare_runout.measured_runout(com, attrs), attrs, paper, slope_model, prof, form)


def paired_from_exit(meas, attrs, paper, slope_model=None, prof=None, form=None) -> dict:
    """``paired_runout`` from the DEM's measured exit and stop (``compare_runout.measured_runout`` keys: v_exit,
    eps, L_flat, t_switch) and the case's attributes (d, theta, g, H_com, h, nu_settled)."""
    pm = as_model(paper)
    rp = pm.rheology()
    sm = as_model(slope_model) if slope_model is not None else pm
    d, theta, g = compare._f(attrs, "d"), compare._f(attrs, "theta"), compare._f(attrs, "g", 9.81)
    H = compare._f(attrs, "H_com")
    hf = flowing_thickness(attrs, rp.nu)
    nan = float("nan")
    out = {"paired_source": "", "paired_scale": nan, "paired_eps_mean_flow": nan, "paired_eq18": nan,
           "paired_solver_L_flat": nan, "ratio_dem_paired_solver": nan, "ratio_dem_paired_eq18": nan,
           "flat_error_solver": nan, "flat_error_eq18": nan, "exact_eps": nan, "exact_v_exit": nan,
           "exact_t_s": nan, "slope_error_eps": nan, "slope_error_v_exit": nan,
           "ratio_dem_eq19_mean_flow": nan, "fluctuation_share": nan, "paired_alt_source": "",
           "paired_solver_L_flat_alt_shape": nan, "paired_shape_spread": nan, "flat_error_solver_alt_shape": nan,
           "I_exit": exit_inertial_number(meas["v_exit"], hf, d, theta, rp.nu, g)}
    spec = exact.CaseSpec(theta=theta, H_com=H if H is not None else nan, mass_h=mass_thickness(attrs), d=d, g=g)
    ex = None
    if H is not None:
        try:
            rs, hs = exact.model_rheology(sm, spec)
            ex = exact.series_exit(H, hs, d, theta, rs, g)
            out.update(exact_eps=ex["eps"], exact_v_exit=ex["v_exit"], exact_t_s=ex["t_s"],
                       slope_error_eps=meas["eps"] / ex["eps"] - 1.0,
                       slope_error_v_exit=meas["v_exit"] / ex["v_exit"] - 1.0)
        except ValueError as exc:
            out["paired_source"] = f"no exact slope theory: {exc}"
    shapes = []  # (source, y [m], v_s [m/s]): the first is the pairing's, the second its alternative
    if prof is not None:
        ep = dem_exit_profile(prof, attrs, meas["t_switch"], hf)
        yy = np.concatenate([ep["y"], [hf]])
        vv = np.concatenate([ep["v"], [0.0]])
        o = np.argsort(yy)
        at = ("at the switch step" if ep["switch_step"] else
              f"at t_s {ep['time'] - meas['t_switch']:+.3g} s (nearest snapshot)")
        shapes.append((f"DEM profile {at}", yy[o], vv[o]))
    elif H is not None:
        for model, e in ((sm, ex), (pm, None)) if sm.name != pm.name else ((pm, ex),):
            try:
                if e is None:
                    e = exact.series_exit(H, hf, d, theta, rp, g)
                v = e["v_s"].copy()
                v[-1] = 0.0  # the flat-plane model's rough base
                shapes.append((f"theory shape ({model.name}) × DEM v_exit", e["y"] * hf / e["y"][-1], v))
            except ValueError as exc:
                out["paired_source"] = f"no theory shape: {exc}"
    if not shapes or not meas["v_exit"] > 0:
        return out
    src, y, v = shapes[0]
    try:
        vs, scale = _scaled(y, v, meas["v_exit"], hf)
        f = flat_from_profile(y, vs, hf, d, rp, g)
    except ValueError as exc:
        out["paired_source"] = f"no paired flat-plane model: {exc}"
        return out
    L = meas["L_flat"]
    out.update(paired_source=src, paired_scale=scale, paired_eps_mean_flow=f["eps_mean_flow"],
               paired_eq18=f["eq18"], paired_solver_L_flat=f["solver_L_flat"],
               ratio_dem_paired_solver=L / f["solver_L_flat"], ratio_dem_paired_eq18=L / f["eq18"],
               flat_error_solver=L / f["solver_L_flat"] - 1.0, flat_error_eq18=L / f["eq18"] - 1.0,
               ratio_dem_eq19_mean_flow=L / (f["eps_mean_flow"] / (rp.mu0 * g)),
               fluctuation_share=1.0 - f["eps_mean_flow"] / meas["eps"] if meas["eps"] > 0 else nan)
    if len(shapes) > 1:
        src2, y2, v2 = shapes[1]
        try:
            alt = flat_from_profile(y2, _scaled(y2, v2, meas["v_exit"], hf)[0], hf, d, rp, g)["solver_L_flat"]
            out.update(paired_alt_source=src2, paired_solver_L_flat_alt_shape=alt,
                       paired_shape_spread=alt / f["solver_L_flat"] - 1.0, flat_error_solver_alt_shape=L / alt - 1.0)
        except ValueError:
            pass
    if form is not None:
        rf = as_model(form).rheology()
        try:
            out["paired_solver_L_flat_form"] = flat_from_profile(y, vs, flowing_thickness(attrs, rf.nu), d, rf,
                                                                 g)["solver_L_flat"]
        except ValueError:
            out["paired_solver_L_flat_form"] = nan
    return out
