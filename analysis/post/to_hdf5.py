"""Raw LAMMPS output of one case -> ``com.h5`` and ``profiles.h5``."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.post import h5io
from analysis.dem.decks import time_step
from analysis.dem.lammps_output import read_ave_chunk, read_ave_time
from analysis.scenes import Case


def case_attributes(case: Case, layer: dict, run: dict) -> dict:
    """Every parameter and fact of a case, for HDF5 attributes."""
    attrs = case.attributes()
    attrs.update(
        d=case.material["d"],
        dt=time_step(case.material, case.numerics),
        n_grains=layer["n_flow"],
        n_base=layer["n_base"],
        h=layer["h"],
        h_d_measured=layer["h_d_measured"],
        nu_settled=layer["nu_bulk"],
        y_surface=layer["y_surface"],
        slope_length=case.slope_length if case.slope_length is not None else "none",
        lammps_version=run["lammps_version"],
        ranks=run["ranks"],
        loop_s=run["loop_s"],
        max_overlap_d=run["max_overlap_d"],
        deck_sha256=run["deck_sha256"],
    )
    return attrs


def _load(lammps_dir, layer_json) -> tuple[dict, dict]:
    layer = json.loads(Path(layer_json).read_text())
    run = json.loads((Path(lammps_dir) / "run.json").read_text())
    return layer, run


def com_series(case: Case, lammps_dir, layer_json, out) -> None:
    """Write ``com.h5`` from the in-situ COM series (fix ave/time)."""
    layer, run = _load(lammps_dir, layer_json)
    s = read_ave_time(Path(lammps_dir) / "com.txt")
    h5io.write_com(out, s["t"], s["x_com"], s["v_com"], s["ke"], s["stage"].astype(int),
                   case_attributes(case, layer, run))


def in_situ_profiles(case: Case, lammps_dir, layer_json) -> dict[str, np.ndarray]:
    """Depth profiles from fix ave/chunk: mass-weighted vx and area fraction per bin.

    ``y`` is depth below the settled free surface (the paper's axis), positive
    downwards; bins above the surface have negative y.
    """
    layer, _ = _load(lammps_dir, layer_json)
    steps, names, values = read_ave_chunk(Path(lammps_dir) / "profiles.txt")
    col = {n: i for i, n in enumerate(names)}
    count = values[:, :, col["Ncount"]]
    mean_mass = values[:, :, col["mass"]]
    mean_mvx = values[:, :, col["v_mvx"]]
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = np.where(count > 0, mean_mvx / np.where(mean_mass > 0, mean_mass, 1.0), 0.0)
    solid = values[:, :, col["density/mass"]] / case.material["rho_p"]
    y = layer["y_surface"] - values[0, :, col["Coord1"]]
    order = np.argsort(y)
    dt = time_step(case.material, case.numerics)
    return {"y": y[order], "time": steps * dt, "vx": vx[:, order], "solid_fraction": solid[:, order],
            "count": count[:, order]}


def depth_profiles(case: Case, lammps_dir, layer_json, out) -> None:
    """Write ``profiles.h5`` from the in-situ chunk averages."""
    layer, run = _load(lammps_dir, layer_json)
    p = in_situ_profiles(case, lammps_dir, layer_json)
    attrs = case_attributes(case, layer, run)
    attrs.update(source="fix ave/chunk (in situ)", bin_height=case.outputs["profile_bin_d"] * case.material["d"])
    h5io.write_profiles(out, p["y"], p["time"], p["vx"], p["solid_fraction"], p["count"], attrs)


def dump_depth_profiles(case: Case, lammps_dir, layer_json, out) -> None:
    """Write ``profiles_dump.h5`` from the per-atom dump, read with MDAnalysis."""
    from analysis.post.dump_profiles import DepthProfiles
    from analysis.dem.grains import open_dump

    layer, run = _load(lammps_dir, layer_json)
    dt = time_step(case.material, case.numerics)
    u = open_dump(Path(lammps_dir) / "dump.lammpstrj", dt=dt)
    profiles = DepthProfiles(
        u.select_atoms("type 1"),
        bin_height=case.outputs["profile_bin_d"] * case.material["d"],
        y_top=1.5 * layer["y_surface"] + 5 * case.material["d"],
        ylo=layer["ylo"],
        y_surface=layer["y_surface"],
        rho_p=case.material["rho_p"],
    ).run()
    r = profiles.results
    attrs = case_attributes(case, layer, run)
    attrs.update(source="per-atom dump via MDAnalysis", bin_height=profiles.bin_height)
    h5io.write_profiles(out, r.y, r.time, r.vx, r.solid_fraction, r.count, attrs)
