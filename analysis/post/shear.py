"""Plane-shear output -> ``shear.h5``: mu, phi and I of the steady window, with the block
series and the velocity profile across the cell.

The deck (``lammps_inputs/in.shear.lmp``) writes one row of block means per block
(``shear.txt``: time, p_yy, tau = -p_xy, p_xx, phi, gdot) and one velocity profile per block
(``profiles.txt``, bins of the reduced height), and stops when the last ``steady_blocks``
blocks show no trend of mu and phi (``LONGRUNOUT shear_steady`` in the log).  The steady
window is those blocks.  Per block, mu = <tau>/<p_yy> (the ratio of the block means, as
da Cruz et al. 2005 average stresses) and I = <gdot> d / sqrt(<p_yy>/rho_p); the window
values are the means of the block values, their standard errors the standard deviation
of the block values over sqrt(M): blocks of one strain or more are much longer than the
correlation strain of the stresses, so the block values are nearly independent
(docs/plane_shear.md).

Homogeneity: the window-mean velocity profile vx(y) is fitted by a line; its slope is
the measured shear rate (``gdot_profile``, against the imposed ``gdot``), and the largest
deviation of a bin from the line over the velocity jump across the cell is
``profile_nonlinearity`` (0 for homogeneous shear); the smallest and largest shear rate
between neighbouring bins over the mean are ``local_rate_min`` and ``local_rate_max`` (1 for
homogeneous shear; bin noise of a 400-grain cell is about +-0.1).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from analysis.dem.lammps_output import marker, read_ave_chunk, read_ave_time
from analysis.dem.shear import shear_values
from analysis.post import h5io
from analysis.scenes import ShearCase

_B = ("block_time",)
_Y = ("y_reduced",)
V = h5io.Variable
SHEAR_VARIABLES = {
    "block_time": V(_B, "s", "simulated time at the end of the block", {"axis": "T"}),
    "block_strain": V(_B, "1", "shear strain at the end of the block"),
    "p_yy": V(_B, "Pa", "block mean of the normal stress p_yy (servo target: pressure)"),
    "tau": V(_B, "Pa", "block mean of the shear stress -p_xy"),
    "p_xx": V(_B, "Pa", "block mean of the normal stress p_xx; its kinetic part includes the cell's uniform x drift "
                        "relative to temp/deform's streaming profile (docs/plane_shear.md: 2-17 % of p_yy at I = 0.04-0.1)"),
    "phi": V(_B, "1", "block mean of the solid (area) fraction of unit-depth disks"),
    "gdot": V(_B, "1/s", "block mean of the imposed shear rate (velocity jump over the cell height)"),
    "mu": V(_B, "1", "friction coefficient of the block, <tau>/<p_yy>"),
    "I": V(_B, "1", "inertial number of the block, <gdot> d / sqrt(<p_yy>/rho_p)"),
    "in_window": V(_B, "1", "block of the final steady window",
                   {"flag_values": np.array([0, 1], np.int8), "flag_meanings": "transient steady_window"}),
    "y_reduced": V(_Y, "1", "bin centre as a fraction of the cell height", {"axis": "Y"}),
    "vx_profile": V(_Y, "m/s", "mean grain velocity along x over the steady window (frame of the deck)"),
    "number_density_profile": V(_Y, "1/m^2", "grain centres per unit area over the steady window"),
}
# units and meanings of the scalar results (attributes), stored as the JSON attributes
# attribute_units and attribute_long_names as in analysis.post.h5io
ATTRIBUTE_VARIABLES = {
    "mu": ("1", "mean of the block mu over the steady window"), "mu_sem": ("1", "its standard error"),
    "phi": ("1", "mean of the block phi over the steady window"), "phi_sem": ("1", "its standard error"),
    "I": ("1", "mean of the block I over the steady window"), "I_sem": ("1", "its standard error"),
    "p_yy_mean": ("Pa", "mean normal stress over the steady window"),
    "gdot_mean": ("1/s", "mean imposed shear rate over the steady window"),
    "gdot_profile": ("1/s", "slope of a line fitted to the window-mean velocity profile"),
    "profile_nonlinearity": ("1", "largest deviation of a profile bin from that line over the velocity jump"),
    "local_rate_min": ("1", "smallest shear rate between neighbouring bins over gdot_mean"),
    "local_rate_max": ("1", "largest shear rate between neighbouring bins over gdot_mean"),
    "cell_height": ("m", "mean cell height over the steady window"), "cell_width": ("m", "cell width"),
    "window_strain": ("1", "strain of the steady window"), "total_strain": ("1", "strain of the whole run"),
    "steady_time": ("s", "simulated time of the steady stop"), "dt": ("s", "time step"),
    "shear_rate": ("1/s", "imposed shear rate of the deck"), "pressure": ("Pa", "target normal stress"),
    "loop_s": ("s", "wall time of the LAMMPS loop (LAMMPS's Loop time)"),
    "cpu_s": ("s", "CPU time of the LAMMPS process (none: not recorded by the run)"),
    "max_overlap_d_measured": ("1", "largest grain overlap [d]"),
    "steady_block": ("1", "index of the block at which the deck stopped (0 = first)"),
    "steady_replay_block": ("1", "first block at which the numpy replay of the deck's test passes (-1: none)"),
}


def _sem(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size > 1 else float("nan")


def reduce_shear(case: ShearCase, lammps_dir) -> dict:
    """Datasets and attributes of ``shear.h5`` from the raw folder of a shear run."""
    lammps_dir = Path(lammps_dir)
    label = f"shear case {case.scene}/{case.name}"
    run = json.loads((lammps_dir / "run.json").read_text())
    steady = marker({"markers": run["markers"]}, "shear_steady")
    values = shear_values(case)
    s = read_ave_time(lammps_dir / "shear.txt")
    step = s["TimeStep"].astype(int)
    stop = int(steady["step"])
    m = case.steady_blocks
    in_window = (step <= stop) & (step > stop - m * values["block"])
    if int(in_window.sum()) != m or step[in_window][-1] != stop:
        raise ValueError(f"{label}: shear.txt holds {int(in_window.sum())} blocks in the final window, "
                         f"expected {m} ending at step {stop}")
    d, rho_p = case.material["d"], case.material["rho_p"]
    mu = s["tau"] / s["p_yy"]
    inertial = s["gdot"] * d / np.sqrt(s["p_yy"] / rho_p)
    # the same numbers as the deck's test: mean of the window's block mu and phi
    if not np.isclose(mu[in_window].mean(), steady["mu_mean"], rtol=1e-6):
        raise ValueError(f"{label}: window mean mu {mu[in_window].mean():.8g} differs from the deck's "
                         f"{steady['mu_mean']:.8g}")
    # the deck's test replayed in numpy on the written block means (12 digits): the first block
    # at which it passes, for the record (-1: never; a borderline test may flip at 12 digits)
    ok = steady_test({"mu": mu, "phi": s["phi"], "p_yy": s["p_yy"]}, m, case.steady_k, case.steady_tol)
    ok[:values["min_blocks"] - 1] = False
    replay_block = int(np.argmax(ok)) if ok.any() else -1
    csteps, names, chunks = read_ave_chunk(lammps_dir / "profiles.txt")
    col = {n: i for i, n in enumerate(names)}
    keep = np.isin(csteps, step[in_window])
    if int(keep.sum()) != m:
        raise ValueError(f"{label}: profiles.txt holds {int(keep.sum())} profiles of the window, expected {m}")
    y = chunks[0, :, col["Coord1"]]
    vx = chunks[keep][:, :, col["vx"]].mean(axis=0)
    density = chunks[keep][:, :, col["density/number"]].mean(axis=0)
    # the cell height of the window from phi: area of the disks / (phi * width)
    cell_width = values["n_grains"] ** 0.5 * 1.25 * d
    grains_area = _grains_area(lammps_dir, case)
    height = grains_area / (float(s["phi"][in_window].mean()) * cell_width)
    slope, intercept = np.polyfit(y * height, vx, 1)
    jump = abs(slope) * height
    nonlinearity = float(np.max(np.abs(vx - (slope * y * height + intercept))) / jump)
    # local shear rate between neighbouring bins over the imposed mean rate (1 everywhere when homogeneous)
    local_rate = np.diff(vx) / (np.diff(y) * height) / float(s["gdot"][in_window].mean())
    datasets = {"block_time": s["t"], "block_strain": np.cumsum(s["gdot"] * values["block"] * values["dt"]),
                "p_yy": s["p_yy"], "tau": s["tau"], "p_xx": s["p_xx"], "phi": s["phi"], "gdot": s["gdot"],
                "mu": mu, "I": inertial, "in_window": in_window.astype(np.int8), "y_reduced": y,
                "vx_profile": vx, "number_density_profile": density}
    w = in_window
    attrs = case.attributes()
    attrs.update(
        mu=float(mu[w].mean()), mu_sem=_sem(mu[w]), phi=float(s["phi"][w].mean()), phi_sem=_sem(s["phi"][w]),
        I=float(inertial[w].mean()), I_sem=_sem(inertial[w]), p_yy_mean=float(s["p_yy"][w].mean()),
        gdot_mean=float(s["gdot"][w].mean()), gdot_profile=float(slope), profile_nonlinearity=nonlinearity,
        local_rate_min=float(local_rate.min()), local_rate_max=float(local_rate.max()),
        cell_height=float(height), cell_width=float(cell_width), window_blocks=m,
        window_strain=float(m * values["block_strain"]), total_strain=float(datasets["block_strain"][-1]),
        steady_time=float(steady["time"]), steady_step=stop, dt=values["dt"], shear_rate=values["shear_rate"],
        n_grains=values["n_grains"], steady_mu_slope=steady["mu_slope"], steady_mu_se=steady["mu_se"],
        steady_mu_drift=steady["mu_drift"], steady_phi_slope=steady["phi_slope"],
        steady_phi_se=steady["phi_se"], steady_phi_drift=steady["phi_drift"],
        steady_p_slope=steady["p_slope"], steady_p_se=steady["p_se"], steady_p_drift=steady["p_drift"],
        steady_replay_block=replay_block, steady_block=int(np.nonzero(step == stop)[0][0]),
        lammps_version=run["lammps_version"], ranks=run["ranks"], loop_s=run["loop_s"],
        cpu_s=run.get("cpu_s", "none"),
        max_overlap_d_measured=run["max_overlap_d"], deck_sha256=run["deck_sha256"],
        source="lammps_inputs/in.shear.lmp: fix ave/time block means, fix ave/chunk profiles",
    )
    known = sorted(k for k in attrs if k in ATTRIBUTE_VARIABLES)
    attrs["attribute_units"] = json.dumps({k: ATTRIBUTE_VARIABLES[k][0] for k in known}, sort_keys=True)
    attrs["attribute_long_names"] = json.dumps({k: ATTRIBUTE_VARIABLES[k][1] for k in known}, sort_keys=True)
    return {"datasets": datasets, "attrs": attrs}


def _grains_area(lammps_dir: Path, case: ShearCase) -> float:
    """Total disk area [m^2] of the cell, from the radii of its first overlap snapshot."""
    from analysis.dem.shear import read_triclinic_dump

    frame = read_triclinic_dump(lammps_dir / "overlap.dump")[0]
    return float(np.sum(np.pi * frame["radius"] ** 2))


def write_shear_h5(case: ShearCase, lammps_dir, out) -> dict:
    """Write ``shear.h5`` (atomic); return its attributes."""
    r = reduce_shear(case, lammps_dir)
    h5io.write_datasets(out, r["datasets"], SHEAR_VARIABLES, r["attrs"])
    return r["attrs"]


def steady_test(series: dict[str, np.ndarray], m: int, k: float, tol: float) -> np.ndarray:
    """The deck's steady test replayed on block values (numpy, independent of the deck):
    ``ok[j]`` is True when, for every series (mu, phi, p_yy, ...), the least-squares line through
    the M blocks ending at block j has |slope| < k SE(slope) and |slope| M / |mean| < tol.
    Blocks j < M - 1 (no full window) are False."""
    n = len(next(iter(series.values())))
    ok = np.zeros(n, bool)
    x = np.arange(m, dtype=float)
    for j in range(m - 1, n):
        good = True
        for values in series.values():
            y = np.asarray(values[j - m + 1:j + 1], float)
            xm, ym = x.mean(), y.mean()
            var_x = np.mean((x - xm) ** 2)
            slope = np.mean((x - xm) * (y - ym)) / var_x
            res = max(np.mean((y - ym) ** 2) - slope ** 2 * var_x, 0.0)
            se = math.sqrt(res / ((m - 2) * var_x))
            good &= abs(slope) < k * se and abs(slope) * m / abs(ym) < tol
        ok[j] = good
    return ok
