"""Render the LAMMPS input decks of ``lammps_inputs/`` for one packing or case.

Templates are Jinja2 (``{{ name }}``; LAMMPS's own ``${var}`` is left alone)
rendered with ``StrictUndefined``: a placeholder without a value is an error,
not an empty string.  Every time, count and length is converted here from the
config's SI seconds and grain diameters into LAMMPS steps and metres, so the
rendered deck holds plain numbers and runs by hand with ``lmp -in``.
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import jinja2

from analysis.dem.contact import ContactModel
from analysis.scenes import Case

TEMPLATES = Path(__file__).resolve().parents[2] / "lammps_inputs"

# Settling: at rest when the kinetic energy per unit mass of the flowing grains
# is below KE_SETTLED_GD * g * d (rms speed ~ 1.4 mm/s for d = 0.1 m) ...
KE_SETTLED_GD = 1e-6
# ... and at most this long [s] (a 96 d layer settles in well under this).
SETTLE_MAX_S = 30.0
THERMO_LINES = 50  # thermo lines per run: enough to follow progress (cpuremain)


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def contact_model(material: dict, E: float) -> ContactModel:
    """The grain contact of a case: material keys of the config, stiffness of its fidelity."""
    return ContactModel(
        E=E,
        poisson=material["poisson"],
        rho_p=material["rho_p"],
        mu_gg=material["mu_gg"],
        damping=material["damping"],
        gamma=material["gamma"],
        restitution=material["restitution"],
        tangential_stiffness=material["tangential_stiffness"],
    )


def time_step(material: dict, numerics: dict) -> float:
    """dt [s] = dt_factor * 0.1 * d * sqrt(rho_p / E) (paper, section 2.1)."""
    contact = contact_model(material, numerics["E"])
    return numerics["dt_factor"] * contact.paper_time_step(material["d"])


def steps(seconds: float, dt: float) -> int:
    """Whole number of steps (at least 1) covering ``seconds``."""
    return max(1, int(math.ceil(seconds / dt - 1e-9)))


def deck_hash(text: str) -> str:
    """SHA-256 of a rendered deck, stored with its results."""
    return hashlib.sha256(text.encode()).hexdigest()


def _common(material: dict, numerics: dict) -> dict:
    d = material["d"]
    contact = contact_model(material, numerics["E"])
    return {
        "contact": contact.lammps_params(d, pair_style=numerics.get("pair_style", "granular")),
        "rho_p": material["rho_p"],
        "g": material["g"],
        "dt": time_step(material, numerics),
        "skin": numerics["skin_d"] * d,
    }


def settle_values(case: Case, box_height: float, data_file: str = "initial.data") -> dict:
    """Placeholder values of ``in.settle.lmp`` for the packing of ``case``."""
    values = _common(case.material, case.numerics)
    dt, g, d = values["dt"], case.material["g"], case.material["d"]
    t_min = math.sqrt(2 * box_height / g) + 0.5  # free fall from the top, plus margin
    max_steps = steps(SETTLE_MAX_S + t_min, dt)
    values.update(
        data_file=data_file,
        t_min_s=round(t_min, 3),
        ke_settled=KE_SETTLED_GD * g * d,
        max_time_s=SETTLE_MAX_S + round(t_min, 3),
        max_steps=max_steps,
        check_every=steps(0.05, dt),
        thermo_every=max(1, max_steps // THERMO_LINES),
    )
    return values


def flow_values(case: Case, h_top: float, restart_file: str = "settled.restart") -> dict:
    """Placeholder values of ``in.flow.lmp`` for ``case``.

    ``h_top`` [m] is the height of the settled free surface above the base
    centres; it sets the extent of the profile bins.
    """
    values = _common(case.material, case.numerics)
    dt, d = values["dt"], case.material["d"]
    out = case.outputs
    com_every = steps(out["com_every_s"], dt)
    slope_max_s = case.duration_s
    total_s = slope_max_s + (case.flat_max_s if case.has_flat else 0.0)
    values.update(
        scene=case.scene,
        case=case.name,
        h_d=case.h_d,
        theta=case.theta,
        H_com=case.H_com,
        has_flat=case.has_flat,
        restart_file=restart_file,
        com_every=com_every,
        halt_every=max(1, com_every // 10),
        slope_stop=case.slope_stop,
        slope_max_s=slope_max_s,
        slope_max_steps=steps(slope_max_s, dt),
        slope_length=case.slope_length,
        v_stop=case.v_stop,
        flat_max_s=case.flat_max_s,
        flat_max_steps=steps(case.flat_max_s, dt),
        thermo_every=max(1, steps(total_s, dt) // THERMO_LINES),
        check_every_steps=max(1, steps(total_s, dt) // out["overlap_checks"]),
        profiles=out["profiles_every_s"] is not None,
        dumps=out["dumps_every_s"] is not None,
    )
    if values["profiles"]:
        every = steps(out["profiles_every_s"], dt)
        values.update(
            bin_height=out["profile_bin_d"] * d,
            profile_top=1.5 * h_top + 5 * d,
            # instantaneous snapshots, like the dumps (so the two can be compared)
            profile_every=every,
            profile_nrepeat=1,
            profile_nevery=every,
        )
    if values["dumps"]:
        values["dump_every"] = steps(out["dumps_every_s"], dt)
    if case.slope_stop == "steady":
        # fix ave/time needs Nfreq = a multiple of Nevery >= Nevery * Nrepeat
        nrepeat = min(100, steps(case.steady_window_s, dt))
        nevery = max(1, steps(case.steady_window_s, dt) // nrepeat)
        values.update(
            steady_window=nevery * nrepeat,
            steady_window_s=case.steady_window_s,
            steady_nrepeat=nrepeat,
            steady_nevery=nevery,
            steady_tol=case.steady_tol,
        )
    return values


def render(template: str, values: dict) -> str:
    """Render ``lammps_inputs/<template>`` with ``values`` (all placeholders required)."""
    return _environment().get_template(template).render(**values)
