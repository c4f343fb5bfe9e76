"""Does ``pair_style gran/hertz/history`` reproduce the ``granular`` contact of the paper?

Mapping (``analysis.dem.contact`` docstring): F_n = a (Kn delta - m_eff gamma_n delta'),
F_t = -a (Kt ds + m_eff gamma_t v_t), a = sqrt(delta R_eff), so Kn = 4/3 E_eff, Kt = k_t,
gamma_n = eta_n0, gamma_t = 0, xmu = mu_gg, dampflag 0.

1. Two-grain collisions (``lammps_inputs/in.two_grain.lmp``) with both styles: restitution,
   tangential velocity and spin after the hit.
2. One settled layer (the project's ``in.flow.lmp`` from one restart) run with each style:
   grain positions compared snapshot by snapshot (the overlap dumps of each run), v_COM(t).
"""
from __future__ import annotations

import json

import numpy as np

from analysis.dem.contact import ContactModel
from analysis.dem.grains import open_dump
from analysis.dem.restitution import run_two_grain

from lrobench.runs import Measured
from lrobench.tables import lammps_version, machine, now_utc, write_csv

STYLES = ("granular", "gran/hertz/history")


def collisions_csv(csv, material: dict, collisions, log=None) -> None:
    """Snakemake step: one row per (v_n, v_t): e, v_t after and spin with each pair style."""
    c = ContactModel(poisson=material["poisson"], rho_p=material["rho_p"], mu_gg=material["mu_gg"],
                     gamma=material["gamma"], tangential_stiffness=material["tangential_stiffness"])
    stamp = {"date": now_utc(), "machine": machine(), "lammps": lammps_version()}
    rows = []
    for hit in collisions:
        with Measured() as m:  # CPU of the two LAMMPS runs of this row
            g = run_two_grain(c, hit["v_n"], d=material["d"], v_tangential=hit["v_t"], pair_style=STYLES[0])
            k = run_two_grain(c, hit["v_n"], d=material["d"], v_tangential=hit["v_t"], pair_style=STYLES[1])
        rows.append({"E": c.E, "v_n": hit["v_n"], "v_t": hit["v_t"],
                     "e_granular": g["restitution"], "e_hertz_history": k["restitution"],
                     "abs_de": abs(g["restitution"] - k["restitution"]),
                     "vt_after_granular": g["vt_after"], "vt_after_hertz_history": k["vt_after"],
                     "omega_granular": g["omega_mean"], "omega_hertz_history": k["omega_mean"], "cpu_s": m.cpu_s,
                     **stamp})
    write_csv(csv, rows)


def _frames(raw_dir, dt_s: float) -> list[tuple[float, np.ndarray]]:
    """(time [s], positions sorted by atom id [m]) of every snapshot of a run's overlap dump."""
    u = open_dump(f"{raw_dir}/overlap.dump", dt=dt_s)
    out = []
    for ts in u.trajectory:
        order = np.argsort(u.atoms.ids)
        out.append((float(ts.time), u.atoms.positions[order, :2].astype(float).copy()))
    return out


def layer_csv(records, csv, material: dict, log=None) -> None:
    """Snakemake step: the same layer run with both styles, compared snapshot by snapshot.

    ``records`` are the run_group records of the pair_style study: each holds one flow
    per style from one settled packing.  Rows: snapshot time, max |dx| [d] between the
    styles, relative difference of v_COM at that time, and each style's loop CPU.
    """
    d = material["d"]
    rows = []
    for path in records:
        rec = json.loads(open(path).read())
        runs = {r["pair_style"]: r for r in rec["flows"]}
        if set(runs) != set(STYLES):
            raise ValueError(f"{path}: needs one flow per pair style {STYLES}, got {sorted(runs)}")
        g, k = runs[STYLES[0]], runs[STYLES[1]]
        if g["dt_s"] != k["dt_s"]:
            raise ValueError(f"{path}: the two styles ran with different time steps")
        fg, fk = _frames(g["raw"], g["dt_s"]), _frames(k["raw"], k["dt_s"])
        width = g["width_d"] * d
        for i, ((t, xg), (_, xk)) in enumerate(zip(fg, fk)):
            dx = xg - xk
            dx[:, 0] -= width * np.round(dx[:, 0] / width)  # periodic along the flow
            vg = float(np.interp(t, g["com"]["t"], g["com"]["v_com"], left=0.0))
            vk = float(np.interp(t, k["com"]["t"], k["com"]["v_com"], left=0.0))
            rows.append({"packing": rec["settle"]["packing"], "E": g["E"], "dt_factor": g["dt_factor"],
                         "snapshot": i, "t_s": t, "max_dx_d": float(np.hypot(dx[:, 0], dx[:, 1]).max() / d),
                         "v_com_granular": vg, "v_com_hertz_history": vk,
                         "cpu_s_granular": g["cpu_s"], "cpu_s_hertz_history": k["cpu_s"],
                         "steps": g["steps"], "atoms": g["atoms"], "date": g["date"], "machine": machine(),
                         "lammps": g["lammps_version"]})
    write_csv(csv, rows)
