r"""Two-grain restitution: LAMMPS measurement and the analytic viscoelastic prediction.

:func:`measure_restitution` renders ``lammps_inputs/in.two_grain.lmp`` (which includes
``contact.lmp``) for two equal unit-depth disks approaching head-on at relative speed v,
runs it with the project's launcher (:func:`analysis.dem.launch.run_deck`, in a temporary
folder) and returns :math:`e = -v_{\rm rel,after}/v_{\rm rel,before}`.

Independent predictions for ``damping="viscoelastic"``:

* :func:`brilliantov_restitution` -- the expansion of Ramírez, Pöschel, Brilliantov &
  Schwager (PRE 60, 4465, 1999) :math:`e = 1 - C_1 A\alpha^{2/5}v^{1/5} + C_2 A^2\alpha^{4/5}v^{2/5}`
  with :math:`C_1 = 1.15344`, :math:`C_2 = 0.79826` (A, α: :mod:`analysis.dem.contact`).
* :func:`ode_restitution` -- direct integration of
  :math:`m_{\rm eff}\ddot\xi = -k\sqrt\xi\,(\xi + A\dot\xi)` with SciPy (no LAMMPS),
  ending when ξ returns to 0 (LAMMPS has no ``limit_damping`` here either).
"""
from __future__ import annotations

import math
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
from jinja2 import Environment, FileSystemLoader, StrictUndefined

from analysis.dem.contact import ContactModel, _beta, disk_mass, time_step
from analysis.dem.launch import run_deck

TEMPLATE_DIR = Path(__file__).resolve().parents[2] / "lammps_inputs"

C1 = 1.15344
C2 = 0.79826

_AFTER = re.compile(r"^TWO_GRAIN after vrel (\S+) vtrel (\S+) overlap (\S+) wmean (\S+) wmin (\S+)", re.M)
_BEFORE = re.compile(r"^TWO_GRAIN before vrel (\S+) vtrel (\S+)", re.M)


def template_environment() -> Environment:
    """The project's Jinja2 environment for LAMMPS decks."""
    return Environment(loader=FileSystemLoader(str(TEMPLATE_DIR)),
                       undefined=StrictUndefined, keep_trailing_newline=True)


def render_two_grain(contact: ContactModel, v_impact: float, d: float = 0.1,
                     dt_factor: float = 1.0, v_tangential: float = 0.0,
                     pair_style: str = "granular", d_mean: float | None = None) -> str:
    """Text of the two-grain deck: step = dt_factor x paper step, run = 2 elastic Hertz times.

    ``d_mean`` (default d) is the diameter the damping is calibrated for; d != d_mean
    shows LAMMPS's m_eff dependence for grains smaller/larger than the mean.
    """
    d_mean = d if d_mean is None else d_mean
    if v_impact <= 0.0:
        raise ValueError(f"v_impact must be > 0 m/s, got {v_impact!r}")
    if dt_factor <= 0.0:
        raise ValueError(f"dt_factor must be > 0, got {dt_factor!r}")
    dt = time_step(dt_factor, contact.E, d, contact.rho_p)
    gap = 2.0 * v_impact * dt          # contact starts within ~2 steps
    t_c = contact.hertz_collision_time(v_impact, d)
    nsteps = int(math.ceil((gap / v_impact + 2.0 * t_c) / dt)) + 10
    return template_environment().get_template("in.two_grain.lmp").render(
        d=d, v_impact=v_impact, v_tangential=v_tangential, gap=gap, rho_p=contact.rho_p,
        dt=dt, nsteps=nsteps, contact=contact.lammps_params(d_mean, pair_style=pair_style),
    )


def run_two_grain(contact: ContactModel, v_impact: float, d: float = 0.1,
                  dt_factor: float = 1.0, v_tangential: float = 0.0,
                  pair_style: str = "granular", d_mean: float | None = None) -> dict:
    """Run the two-grain deck; return velocities before/after, spins and the per-step trace."""
    deck = render_two_grain(contact, v_impact, d, dt_factor, v_tangential, pair_style, d_mean)
    label = f"two-grain collision (v = {v_impact:g} m/s, {pair_style}, {contact.damping})"
    with tempfile.TemporaryDirectory(prefix="two_grain_") as tmp:
        # run_deck raises LammpsRunError (scratch folder removed) if LAMMPS fails
        work, _info = run_deck(deck, "in.two_grain.lmp", {}, Path(tmp) / "two_grain", label=label)
        log = (work / "log.lammps").read_text(errors="replace")
        trace = np.loadtxt(work / "two_grain.dat", comments="#", ndmin=2)
        shutil.rmtree(work, ignore_errors=True)
    before, after = _BEFORE.search(log), _AFTER.search(log)
    if before is None or after is None:
        raise RuntimeError(f"{label}: TWO_GRAIN lines missing from the LAMMPS log:\n{log[-3000:]}")
    vb, vtb = map(float, before.groups())
    va, vta, ov, w1, w2 = map(float, after.groups())
    if ov >= 0.0:
        raise RuntimeError(f"grains still in contact at the end of the run (overlap {ov:g} m)")
    touching = trace[:, 2] > 0.0
    dt = time_step(dt_factor, contact.E, d, contact.rho_p)
    return {
        "vrel_before": vb, "vrel_after": va, "vt_before": vtb, "vt_after": vta,
        "omega_mean": w1, "omega_min": w2, "restitution": -va / vb,
        "max_overlap": float(trace[:, 2].max()),
        "contact_time": float(touching.sum() * dt),
        "dt": dt, "trace": trace,
    }


def measure_restitution(contact: ContactModel, v_impact: float, d: float = 0.1,
                        dt_factor: float = 1.0) -> float:
    """Normal restitution e = -v_rel,after / v_rel,before measured with LAMMPS."""
    return run_two_grain(contact, v_impact, d, dt_factor)["restitution"]


def restitution_curve(contact: ContactModel, velocities, d: float = 0.1,
                      dt_factor: float = 1.0) -> np.ndarray:
    """e measured at each impact speed (array like ``velocities``)."""
    return np.array([measure_restitution(contact, float(v), d, dt_factor) for v in velocities])


# ---- analytic viscoelastic restitution ---------------------------------------------------
def brilliantov_c1() -> float:
    """C1 = 2 (5/4)^{3/5} (2/5) B(3/5, 3/2) from first-order perturbation (= 1.15344)."""
    return 2.0 * 1.25**0.6 * 0.4 * _beta(0.6, 1.5)


def brilliantov_restitution(contact: ContactModel, v_impact, d: float = 0.1,
                            d_mean: float | None = None, order: int = 2):
    """Ramírez et al. (1999) expansion of e(v) for two equal disks of diameter d.

    ``d_mean`` sets the damping calibration (η_n0 from the mean grain, default d).
    """
    if contact.damping != "viscoelastic":
        raise ValueError("brilliantov_restitution needs damping='viscoelastic'")
    d_mean = d if d_mean is None else d_mean
    x = contact.dissipative_time(d_mean, d) * contact.hertz_alpha(d) ** 0.4 * np.asarray(v_impact, float) ** 0.2
    e = 1.0 - C1 * x
    if order >= 2:
        e = e + C2 * x**2
    return e


def ode_restitution(contact: ContactModel, v_impact: float, d: float = 0.1,
                    d_mean: float | None = None) -> float:
    """e from integrating m_eff ξ'' = -k sqrt(ξ)(ξ + A ξ') with SciPy until ξ = 0."""
    from scipy.integrate import solve_ivp

    d_mean = d if d_mean is None else d_mean
    alpha = contact.hertz_alpha(d)
    a_diss = contact.dissipative_time(d_mean, d) if contact.damping == "viscoelastic" else 0.0
    # scale: ξ in units of ξ_m, t in units of ξ_m/v
    xi_m = contact.hertz_max_overlap(v_impact, d)
    tau = xi_m / v_impact
    kappa = alpha * xi_m**1.5 * tau**2 / xi_m      # = 5/4 by construction
    b = a_diss / tau

    def rhs(_t, y):
        xi, u = y
        s = math.sqrt(max(xi, 0.0))
        return [u, -kappa * s * (xi + b * u)]

    def leave(_t, y):
        return y[0]
    leave.terminal, leave.direction = True, -1

    sol = solve_ivp(rhs, (0.0, 50.0), [1e-12, 1.0], events=leave, rtol=1e-11, atol=1e-13,
                    method="DOP853")
    if not sol.t_events[0].size:
        raise RuntimeError("ODE collision did not end")
    return float(-sol.y_events[0][0][1])


__all__ = ["measure_restitution", "restitution_curve", "run_two_grain", "render_two_grain",
           "brilliantov_restitution", "brilliantov_c1", "ode_restitution", "disk_mass",
           "template_environment"]
