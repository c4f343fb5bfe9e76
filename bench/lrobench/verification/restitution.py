"""Restitution e(v) of two equal disks, LAMMPS against two independent predictions.

Each row: E [Pa], d/d_mean (grain size relative to the damping calibration,
d_mean = the config's d), v_impact [m/s], e measured with LAMMPS for
``damping viscoelastic`` (``lammps_inputs/in.two_grain.lmp`` run by
:func:`analysis.dem.restitution.run_two_grain`), the Ramirez et al. (1999)
second-order expansion and a SciPy integration of the same force law (both with
LAMMPS's m_eff-dependent damping), the expansion for the paper's
mass-independent damping, and e measured with ``damping coeff_restitution``
(set value ``restitution``).
"""
from __future__ import annotations

from analysis.dem.contact import ContactModel
from analysis.dem.restitution import C1, C2, ode_restitution, run_two_grain

from lrobench.runs import Measured
from lrobench.tables import lammps_version, machine, now_utc, write_csv


def _contact(material: dict, E: float, **kw) -> ContactModel:
    return ContactModel(E=E, poisson=material["poisson"], rho_p=material["rho_p"], mu_gg=material["mu_gg"],
                        gamma=material["gamma"], tangential_stiffness=material["tangential_stiffness"], **kw)


def restitution_table(material: dict, velocities, moduli, sizes, restitution: float) -> list[dict]:
    """One row per (E, size, v): measured and predicted restitution."""
    d_mean = material["d"]
    rows = []
    for E in moduli:
        visco = _contact(material, E)
        const = _contact(material, E, damping="coeff_restitution", restitution=restitution)
        for s in sizes:
            d = s * d_mean
            for v in velocities:
                x = visco.dissipative_time(d_mean, d) * visco.hertz_alpha(d) ** 0.4 * v**0.2
                # the paper's damping has no m_eff factor: A is the mean pair's for every pair
                x_paper = visco.dissipative_time(d_mean) * visco.hertz_alpha(d) ** 0.4 * v**0.2
                with Measured() as m:  # CPU of the two LAMMPS runs of this row
                    e_visco = run_two_grain(visco, v, d=d, d_mean=d_mean)["restitution"]
                    e_const = run_two_grain(const, v, d=d, d_mean=d_mean)["restitution"]
                rows.append({
                    "E": E, "d_over_dmean": s, "v_impact": v,
                    "e_viscoelastic": e_visco,
                    "e_brilliantov": 1 - C1 * x + C2 * x * x,
                    "e_ode": ode_restitution(visco, v, d=d, d_mean=d_mean),
                    "e_paper_brilliantov": 1 - C1 * x_paper + C2 * x_paper * x_paper,
                    "e_coeff_restitution": e_const, "cpu_s": m.cpu_s,
                })
    return rows


def restitution_csv(csv, material: dict, velocities, moduli, sizes, restitution: float, log=None) -> None:
    """Snakemake step: write the restitution table with the date, machine and LAMMPS version."""
    stamp = {"date": now_utc(), "machine": machine(), "lammps": lammps_version()}
    rows = [{**r, **stamp} for r in restitution_table(material, velocities, moduli, sizes, restitution)]
    write_csv(csv, rows)
