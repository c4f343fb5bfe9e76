"""Raw LAMMPS output of one case -> ``com.h5`` and ``profiles.h5``."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.post import h5io
from analysis.dem.decks import flow_values, time_step
from analysis.dem.lammps_output import marker, read_ave_chunk, read_ave_time
from analysis.scenes import Case



def case_attributes(case: Case, layer: dict, run: dict) -> dict:
    """Every parameter (every field of Case, :meth:`Case.attributes`) and fact of a case,
    for HDF5 attributes.  A fact never replaces a parameter: the measured largest
    overlap is ``max_overlap_d_measured``, next to the allowed ``max_overlap_d``."""
    attrs = case.attributes()
    facts = dict(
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
        max_overlap_d_measured=run["max_overlap_d"],
        deck_sha256=run["deck_sha256"],
    )
    clash = sorted(set(facts) & set(attrs))
    if clash:
        raise ValueError(f"case {case.scene}/{case.name}: facts {clash} would overwrite case parameters of the same name")
    attrs.update(facts)
    return attrs


def _load(lammps_dir, layer_json) -> tuple[dict, dict]:
    layer = json.loads(Path(layer_json).read_text())
    run = json.loads((Path(lammps_dir) / "run.json").read_text())
    return layer, run


def stop_attributes(case: Case, layer: dict, run: dict) -> dict:
    """The exact states at the stops of the run (``LONGRUNOUT`` log markers, printed by the
    deck at the step a stop fired) and the steady detector's state, as attributes.

    ``switch_*`` (slope -> flat, slope+flat only) and ``stop_*`` (end of the run): ``step``,
    ``time`` [s], ``x_com`` [m], ``v_com`` [m/s], ``ke`` [J/kg] (read them with
    :func:`analysis.post.h5io.switch_state` / :func:`~analysis.post.h5io.stop_state`);
    ``stop_condition``; ``halt_check_s`` [s] (interval of the stop checks; none for a fixed
    duration); for steady runs ``acceleration_time_s``,
    ``steady_window_used_s``, ``steady_block_s``, ``steady_window_start``, ``steady_slope``,
    ``steady_slope_se``, ``steady_v_mean``, ``steady_drift`` (units and meanings:
    ``h5io.ATTRIBUTE_VARIABLES``, stored as the JSON attributes ``attribute_units`` and
    ``attribute_long_names``);
    ``resumed_at_s``: JSON list of the simulated times of the checkpoints the run was resumed
    from after an interruption (``[]``: it ran in one go).
    """
    info = {"markers": run.get("markers", [])}
    values = flow_values(case, layer["y_surface"])
    keys = tuple(h5io.STATE_FIELDS)

    def state(prefix: str, name: str) -> dict:
        m = marker(info, name)
        return {f"{prefix}_{k}": (int(m[k]) if k == "step" else m[k]) for k in keys}

    attrs: dict = {}
    if case.has_flat or case.slope_stop == "distance":  # stops checked every halt_every steps
        attrs["halt_check_s"] = values["halt_every"] * values["dt"]
    if case.has_flat:
        attrs.update(state("switch", "slope_end"), **state("stop", "flat_end"), stop_condition="at_rest")
    else:
        attrs.update(state("stop", "slope_end"), stop_condition=case.slope_stop)
    if case.slope_stop == "steady":
        m = marker(info, "steady")
        attrs.update(halt_check_s=values["steady_block"] * values["dt"],
                     acceleration_time_s=case.acceleration_time_s, steady_window_used_s=m["window"],
                     steady_block_s=values["steady_block_s"], steady_window_start=m["window_start"],
                     steady_slope=m["slope"], steady_slope_se=m["slope_se"], steady_v_mean=m["v_mean"],
                     steady_drift=m["drift"])
    attrs["resumed_at_s"] = json.dumps([t for _step, t in run.get("resumed_from", [])])
    attrs.update(h5io.attribute_metadata(attrs))
    return attrs


def com_series(case: Case, lammps_dir, layer_json, out) -> None:
    """Write ``com.h5`` from the in-situ COM series (fix ave/time), with the exact stop states.

    The deck writes a row of ``com.txt`` at the very step of every stop; this checks
    that each stop state is a sample of the series (same time, same stage) and that
    no time appears twice.
    """
    layer, run = _load(lammps_dir, layer_json)
    s = read_ave_time(Path(lammps_dir) / "com.txt")
    label = f"case {case.scene}/{case.name}"
    if np.any(np.diff(s["t"]) <= 0):
        raise ValueError(f"{label}: com.txt times are not strictly increasing (a duplicate row?)")
    stops = stop_attributes(case, layer, run)
    for prefix, stage in (("switch", h5io.STAGE_SLOPE), ("stop", None)):
        if f"{prefix}_time" not in stops:
            continue
        i = np.nonzero(s["TimeStep"] == stops[f"{prefix}_step"])[0]
        if i.size != 1 or s["t"][i[0]] != stops[f"{prefix}_time"]:
            raise ValueError(f"{label}: com.txt has no row at the {prefix} step {stops[f'{prefix}_step']} "
                             f"(t = {stops[f'{prefix}_time']} s) written by the deck")
        if stage is not None and s["stage"][i[0]] != stage:
            raise ValueError(f"{label}: the {prefix} row of com.txt is in stage {s['stage'][i[0]]:g}, not {stage}")
    attrs = case_attributes(case, layer, run)
    attrs.update(stops)
    attrs.update(h5io.attribute_metadata(attrs))  # the facts' units too, not only the stops'
    h5io.write_com(out, s["t"], s["x_com"], s["v_com"], s["ke"], s["stage"].astype(int), attrs)


def _chunk_profiles(path, rho_p: float, y_surface: float) -> dict[str, np.ndarray]:
    """Steps, depth y [m] (sorted) and the per-bin vx [m/s], solid fraction and count of a
    fix ave/chunk file of in.flow.lmp (columns mass, v_mvx, density/mass)."""
    steps, names, values = read_ave_chunk(path)
    col = {n: i for i, n in enumerate(names)}
    count = values[:, :, col["Ncount"]]
    mean_mass = values[:, :, col["mass"]]
    mean_mvx = values[:, :, col["v_mvx"]]
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = np.where(count > 0, mean_mvx / np.where(mean_mass > 0, mean_mass, 1.0), 0.0)
    solid = values[:, :, col["density/mass"]] / rho_p
    y = y_surface - values[0, :, col["Coord1"]]
    order = np.argsort(y)
    return {"steps": steps, "y": y[order], "vx": vx[:, order], "solid_fraction": solid[:, order],
            "count": count[:, order]}


def in_situ_profiles(case: Case, lammps_dir, layer_json) -> dict[str, np.ndarray]:
    """Depth profiles from fix ave/chunk: mass-weighted vx and area fraction per bin.

    ``y`` is depth below the settled free surface (the paper's axis), positive
    downwards; bins above the surface have negative y.
    """
    layer, _ = _load(lammps_dir, layer_json)
    c = _chunk_profiles(Path(lammps_dir) / "profiles.txt", case.material["rho_p"], layer["y_surface"])
    steps = c["steps"]
    deck = flow_values(case, layer["y_surface"])
    dt = deck["dt"]
    # each profile averages profile_nrepeat samples profile_nevery steps apart, ending at its step
    start = steps - (deck["profile_nrepeat"] - 1) * deck["profile_nevery"]
    out = {"y": c["y"], "time": steps * dt, "time_start": start * dt, "time_end": steps * dt,
           "vx": c["vx"], "solid_fraction": c["solid_fraction"], "count": c["count"],
           "average": deck["profiles_average"]}
    if deck["profiles_average"] == "window":
        # keep the blocks of the final steady window: the last steady_blocks ending at the stop
        _, run = _load(lammps_dir, layer_json)
        stop = int(marker({"markers": run.get("markers", [])}, "steady")["step"])
        keep = (steps <= stop) & (steps > stop - deck["steady_window"])
        if int(np.sum(keep)) != deck["steady_blocks"] or steps[keep][-1] != stop:
            raise ValueError(f"case {case.scene}/{case.name}: profiles.txt holds {int(np.sum(keep))} block "
                             f"averages in the final steady window, expected {deck['steady_blocks']} ending at step {stop}")
        for key in ("time", "time_start", "time_end", "vx", "solid_fraction", "count"):
            out[key] = out[key][keep]
        out["window_start"] = float(out["time_start"][0])
        out["window_end"] = float(out["time_end"][-1])
    return out


def switch_profile(case: Case, lammps_dir, layer_json) -> dict | None:
    """The instantaneous profile the deck writes at the slope -> flat switch step
    (``switch_profile.txt``; slope+flat scenes with profiles, None otherwise), checked to be
    of that very step (the ``slope_end`` marker): ``{"step", "time" [s], "y" [m], "vx" [m/s],
    "solid_fraction", "count"}``."""
    if not (case.has_flat and case.outputs["profiles_every_s"] is not None):
        return None
    layer, run = _load(lammps_dir, layer_json)
    label = f"case {case.scene}/{case.name}"
    path = Path(lammps_dir) / "switch_profile.txt"
    if not path.exists():
        raise FileNotFoundError(f"{label}: {path} missing: the flow deck writes the profile at the switch step "
                                "(lammps_inputs/in.flow.lmp); rerun the rule run_flow of this case")
    c = _chunk_profiles(path, case.material["rho_p"], layer["y_surface"])
    step = int(marker({"markers": run.get("markers", [])}, "slope_end")["step"])
    if c["steps"].size != 1 or int(c["steps"][0]) != step:
        raise ValueError(f"{label}: switch_profile.txt holds steps {c['steps'].tolist()}, expected one profile "
                         f"at the switch step {step}")
    dt = time_step(case.material, case.numerics)
    return {"step": step, "time": step * dt, "y": c["y"], "vx": c["vx"][0],
            "solid_fraction": c["solid_fraction"][0], "count": c["count"][0]}


def depth_profiles(case: Case, lammps_dir, layer_json, out) -> None:
    """Write ``profiles.h5`` from the in-situ chunk averages, with the profile at the switch
    step (``switch_profile``) as its own datasets."""
    layer, run = _load(lammps_dir, layer_json)
    p = in_situ_profiles(case, lammps_dir, layer_json)
    sw = switch_profile(case, lammps_dir, layer_json)
    if sw is not None and not np.allclose(sw["y"], p["y"], rtol=0.0, atol=1e-9):
        raise ValueError(f"case {case.scene}/{case.name}: the switch profile's bins differ from profiles.txt's")
    attrs = case_attributes(case, layer, run)
    attrs.update(source="fix ave/chunk (in situ)", bin_height=case.outputs["profile_bin_d"] * case.material["d"],
                 average=p["average"])
    if p["average"] == "window":
        attrs.update(window_start=p["window_start"], window_end=p["window_end"])
    if sw is not None:
        attrs["switch_step"] = sw["step"]
    attrs.update(h5io.attribute_metadata(attrs))
    h5io.write_profiles(out, p["y"], p["time"], p["vx"], p["solid_fraction"], p["count"], attrs,
                        time_start=p["time_start"], time_end=p["time_end"], switch=sw)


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
    attrs.update(h5io.attribute_metadata(attrs))
    h5io.write_profiles(out, r.y, r.time, r.vx, r.solid_fraction, r.count, attrs)
