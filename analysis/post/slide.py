"""The final deposit of a finite slide: raw LAMMPS output -> ``deposit.h5``.

Horizontal lengths are measured from the face of the back wall (the top of the scarp,
x = 0) and heights from the top of the valley floor (the mean radius of its disks above their
centres).  The glued surface is z_b(x) = max(H - x tan(theta) + r_b (1/cos(theta) - 1), 0):
the slope's top surface (its disks' centre line offset by their mean radius r_b) down to the
valley floor.  Definitions, stated once (``docs/slide.md``):

* **deposit** (the main mass): the flowing grains' horizontal extents [x - r, x + r] sorted by
  left edge are cut into clusters wherever the next grain starts more than ``gap_d`` diameters
  beyond the furthest right edge so far; the deposit is the cluster with the most grains, the
  others are *detached* (counted).
* **toe**: the right edge of the deposit's furthest grain; **tail**: its leftmost left edge.
  L = toe - tail of the released layer (horizontal travel from the top of the mass to the toe).
* **COM** (disk areas as weights): released x_COM,i, final x_COM,f; L_COM = x_COM,f - x_COM,i,
  R_i = x_COM,i - tail(release), R_f = toe - x_COM,f, so that L = R_i + L_COM + R_f (Eq. 23)
  holds by construction; H_COM = y_COM,i - y_COM,f.  Heim's ratio H/L with H the slope height.
* **surface profile**: in bins of ``bin_d`` diameters, the top (y + r) of the highest deposit
  grain centred in the bin; its **thickness** t(x) = top - z_b(x); areas A = sum t dx.
* **foot angle** alpha_fit: over the valley bins (beyond the foot of the slope), atan of minus the
  least-squares slope of t(x) over the *distal* bins -- those beyond the last bin with t >= T_f/2
  (T_f the largest valley thickness) and with t >= ``h_min_d`` diameters
  (:func:`analysis.post.deposit.foot_angle`); NaN with fewer than 3 such bins.
* **energy per unit mass at the foot of the slope**: the kinetic energy per unit mass of the
  flowing grains when their COM crosses the foot (linear interpolation of the series); NaN if it
  never does.
* **strata**: each grain's height in the released layer, normal to the slope (n); strata_rho is
  the Spearman rank correlation of n with the grain's final height above the glued surface over
  the deposit (1: the layer's vertical order kept); order_rho that of the released x with the
  final x (1: the front stays in front).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from analysis.dem.decks import time_step
from analysis.dem.lammps_output import read_ave_time
from analysis.dem.packing import TYPE_BASE, TYPE_FLOW
from analysis.dem.slide import SERIES, TYPE_GATE, WALL_FACE_D
from analysis.dem.slide_cost import predicted_cpu_seconds
from analysis.post import h5io
from analysis.post.deposit import DepositError, foot_angle, read_frame, surface_profile
from analysis.scenes import SlideCase

GAP_D = 1.0  # a gap a grain would fit in ends a cluster
BIN_D = 1.0  # profile bin width [d]
H_MIN_D = 1.5  # the foot-angle fit ignores thicknesses of a single grain layer [d]
END_WALL_CLEARANCE_D = 2.0  # a deposit this close to the end wall is refused [d]


def largest_cluster(left: np.ndarray, right: np.ndarray, gap: float) -> np.ndarray:
    """Mask of the cluster with the most grains: extents sorted by left edge, a new cluster
    wherever a grain starts more than ``gap`` beyond the furthest right edge so far."""
    order = np.argsort(left, kind="stable")
    label = np.empty(left.size, int)
    front, k = -math.inf, 0
    for i in order:
        if front > -math.inf and left[i] > front + gap:
            k += 1
        label[i] = k
        front = max(front, right[i])
    counts = np.bincount(label)
    return label == int(np.argmax(counts))


def glued_surface(x: np.ndarray, H: float, theta: float, r_base: float) -> np.ndarray:
    """Height [m] of the glued surface above the valley floor at x [m] from the back wall's face."""
    t = math.tan(math.radians(theta))
    return np.maximum(H - x * t + r_base * (1.0 / math.cos(math.radians(theta)) - 1.0), 0.0)


def _spearman(a, b) -> float:
    from scipy.stats import spearmanr

    return float(spearmanr(a, b).statistic) if len(a) > 2 else math.nan


def foot_crossing(t, x_com, ke, x_foot: float) -> tuple[float, float]:
    """(time [s], kinetic energy per unit mass [J/kg]) when ``x_com`` first reaches ``x_foot``
    (linear interpolation between series rows); (NaN, NaN) if it never does."""
    t, x_com, ke = (np.asarray(v, float) for v in (t, x_com, ke))
    past = np.nonzero(x_com >= x_foot)[0]
    if past.size == 0:
        return math.nan, math.nan
    i = int(past[0])
    if i == 0:
        return float(t[0]), float(ke[0])
    w = (x_foot - x_com[i - 1]) / (x_com[i] - x_com[i - 1])
    return float(t[i - 1] + w * (t[i] - t[i - 1])), float(ke[i - 1] + w * (ke[i] - ke[i - 1]))


def lammps_cpu_seconds(log_path) -> float:
    """CPU seconds of a LAMMPS run from its log: the sum over its runs of the loop time [s] times
    LAMMPS's own '% CPU use' (the loop time is wall time: on a loaded machine much more than the CPU)."""
    import re

    text = Path(log_path).read_text(errors="replace")
    loops = [float(v) for v in re.findall(r"^Loop time of ([0-9.eE+-]+) on", text, re.MULTILINE)]
    shares = [float(v) for v in re.findall(r"^([0-9.]+)% CPU use", text, re.MULTILINE)]
    if not loops or len(loops) != len(shares):
        raise DepositError(f"{log_path}: {len(loops)} 'Loop time' and {len(shares)} '% CPU use' lines")
    return float(sum(loop * share / 100.0 for loop, share in zip(loops, shares)))


def measure(release: dict, final: dict, d: float, H: float, theta: float, x_end_wall: float | None = None,
            gap_d: float = GAP_D, bin_d: float = BIN_D, h_min_d: float = H_MIN_D) -> dict:
    """Every deposit quantity of the module docstring from the released and final frames.

    ``release``/``final``: :func:`analysis.post.deposit.read_frame` dicts (box coordinates);
    ``d`` [m] the mean diameter; ``H`` [m] the slope height (its base line through (d, H));
    ``theta`` [deg]; ``x_end_wall`` [m] (box coordinate) the face of the end wall.
    """
    x_wall = WALL_FACE_D * d
    th = math.radians(theta)
    x_foot = H / math.tan(th)  # from the wall face
    valley = (release["type"] == TYPE_BASE) & (np.abs(release["y"]) < 1e-9) & (release["x"] > x_wall + x_foot)
    r_base = float(np.mean(release["radius"][valley])) if np.any(valley) else 0.5 * d
    y_floor = r_base
    out: dict = {"y_floor": y_floor, "x_foot": x_foot, "r_base": r_base}
    for tag, frame in (("release", release), ("final", final)):
        if tag == "final" and np.any(frame["type"] == TYPE_GATE):
            raise DepositError("the final frame still holds gate grains")
        flow = frame["type"] == TYPE_FLOW
        ids, x, y, r = frame["id"][flow], frame["x"][flow] - x_wall, frame["y"][flow] - y_floor, frame["radius"][flow]
        if ids.size == 0:
            raise DepositError(f"no flowing grains in the {tag} frame")
        keep = largest_cluster(x - r, x + r, gap_d * d)
        m = r[keep] ** 2
        toe, tail = float(np.max((x + r)[keep])), float(np.min((x - r)[keep]))
        xc, top = surface_profile(x[keep] - tail, (y + r)[keep], toe - tail, bin_d * d)
        xc = xc + tail
        thick = top - glued_surface(xc, H, theta, r_base)
        out[tag] = dict(ids=ids, x=x, y=y, r=r, keep=keep, toe=toe, tail=tail, xc=xc, top=top, thick=thick,
                        area=float(np.nansum(np.clip(thick, 0, None)) * bin_d * d),
                        solid_area=float(math.pi * np.sum(r[keep] ** 2)),
                        x_com=float(np.sum(m * x[keep]) / m.sum()), y_com=float(np.sum(m * y[keep]) / m.sum()),
                        height=y - glued_surface(x, H, theta, r_base),
                        n_detached=int(np.count_nonzero(~keep)), x_max=float(np.max(x + r)))
    rel, fin = out["release"], out["final"]
    if x_end_wall is not None and fin["toe"] > x_end_wall - x_wall - END_WALL_CLEARANCE_D * d:
        raise DepositError(f"the deposit reaches the end wall (toe {fin['toe']:.4g} m from the back wall, end "
                           f"wall at {x_end_wall - x_wall:.4g} m): lengthen slide.<scene>.valley_length_d")
    in_valley = np.isfinite(fin["thick"]) & (fin["xc"] > x_foot)
    T_f = float(np.nanmax(fin["thick"][in_valley])) if np.any(in_valley) else math.nan
    if np.any(in_valley):
        alpha, n_fit, x_half = foot_angle(fin["xc"][in_valley], fin["thick"][in_valley], T_f, h_min_d * d)
    else:
        alpha, n_fit, x_half = math.nan, 0, math.nan
    # strata: height in the released layer normal to the slope (its base line through (0, H + y_floor))
    n_rel = rel["x"] * math.sin(th) + (rel["y"] + y_floor - H) * math.cos(th)
    s_rel = rel["x"] * math.cos(th) - (rel["y"] + y_floor - H) * math.sin(th)
    by_id = {i: k for k, i in enumerate(rel["ids"].tolist())}
    idx = np.array([by_id[i] for i in fin["ids"].tolist()])
    out["grain_n_release"], out["grain_s_release"] = n_rel[idx], s_rel[idx]
    kf = fin["keep"]
    L = fin["toe"] - rel["tail"]
    grains_on_slope = int(np.count_nonzero(fin["x"][kf] < x_foot))
    metrics = {
        "H": H, "theta_deg": theta, "x_foot": x_foot, "A_i": rel["area"], "A_f": fin["area"],
        "A_solid": fin["solid_area"], "h_i": float(np.nanmedian(rel["thick"])),
        "tail_i": rel["tail"], "toe_i": rel["toe"], "toe": fin["toe"], "tail": fin["tail"], "L": L,
        "heim_ratio": H / L,
        "x_com_i": rel["x_com"], "y_com_i": rel["y_com"], "x_com_f": fin["x_com"], "y_com_f": fin["y_com"],
        "R_i": rel["x_com"] - rel["tail"], "L_com": fin["x_com"] - rel["x_com"], "R_f": fin["toe"] - fin["x_com"],
        "H_com": rel["y_com"] - fin["y_com"],
        "T_f": T_f, "alpha_fit_deg": alpha, "alpha_fit_bins": n_fit, "x_distal": x_half,
        "n_grains": int(fin["ids"].size), "n_detached": fin["n_detached"],
        "detached_fraction": fin["n_detached"] / fin["ids"].size, "x_furthest_grain": fin["x_max"],
        "slope_fraction": grains_on_slope / max(1, int(np.count_nonzero(kf))),
        "strata_rho": _spearman(out["grain_n_release"][kf], fin["height"][kf]),
        "order_rho": _spearman(rel["x"][idx][kf], fin["x"][kf]),
    }
    out["metrics"] = metrics
    return out


METRIC_VARIABLES = {
    "H": ("m", "slope height"), "theta_deg": ("degree", "slope angle"),
    "x_foot": ("m", "foot of the slope from the back wall"), "A_i": ("m^2", "profile area of the released layer"),
    "A_f": ("m^2", "profile area of the deposit above the glued surface"),
    "A_solid": ("m^2", "disk area of the deposit's grains"), "h_i": ("m", "median released thickness (vertical)"),
    "tail_i": ("m", "tail of the released layer"), "toe_i": ("m", "toe of the released layer"),
    "toe": ("m", "right edge of the deposit's furthest grain"), "tail": ("m", "leftmost edge of the deposit"),
    "L": ("m", "toe - tail_i: horizontal travel from the top of the mass"), "heim_ratio": ("1", "H / L"),
    "x_com_i": ("m", "COM of the released layer"), "y_com_i": ("m", "COM height of the released layer"),
    "x_com_f": ("m", "COM of the deposit"), "y_com_f": ("m", "COM height of the deposit"),
    "R_i": ("m", "x_COM,i - tail_i"), "L_com": ("m", "horizontal COM travel"), "R_f": ("m", "spread, toe - x_COM,f"),
    "H_com": ("m", "COM drop"), "T_f": ("m", "largest deposit thickness in the valley"),
    "alpha_fit_deg": ("degree", "foot angle: line fit over the distal valley profile"),
    "alpha_fit_bins": ("1", "bins in the foot-angle fit"), "x_distal": ("m", "start of the distal part (last t >= T_f/2)"),
    "n_grains": ("1", "flowing grains"), "n_detached": ("1", "grains outside the deposit"),
    "detached_fraction": ("1", "n_detached / n_grains"), "x_furthest_grain": ("m", "right edge of the furthest grain"),
    "slope_fraction": ("1", "deposit grains left on the slope (x < x_foot)"),
    "strata_rho": ("1", "Spearman rho, released height in the layer vs final height above the surface"),
    "order_rho": ("1", "Spearman rho, released x vs final x"),
    "t_foot": ("s", "time the COM crosses the foot"), "ke_foot": ("J/kg", "kinetic energy per unit mass then"),
    "y_com_foot": ("m", "COM height then"), "ke_max": ("J/kg", "largest kinetic energy per unit mass"),
    "cpu_predicted_s": ("s", "CPU time predicted by analysis.dem.slide_cost"),
    "cpu_s": ("s", "CPU time of the LAMMPS run (loop times x LAMMPS's % CPU use)"),
    "loop_s": ("s", "wall time of LAMMPS's loops"),
    "simulated_predicted_s": ("s", "simulated time (fill + slide) predicted by analysis.dem.slide_cost"),
}

SLIDE_VARIABLES = {
    "time": h5io.Variable(("time",), "s", "simulated time since the release", {"axis": "T"}),
    "x_com": h5io.Variable(("time",), "m", "COM of the flowing grains from the back wall"),
    "y_com": h5io.Variable(("time",), "m", "COM height of the flowing grains above the valley floor"),
    "front": h5io.Variable(("time",), "m", "rightmost grain centre from the back wall (detached grains included)"),
    "rear": h5io.Variable(("time",), "m", "leftmost grain centre from the back wall"),
    "ke": h5io.Variable(("time",), "J/kg", "kinetic energy of the flowing grains per unit mass"),
    "x": h5io.Variable(("x",), "m", "profile bin centre from the back wall", {"axis": "X"}),
    "surface": h5io.Variable(("x",), "m", "deposit surface height above the valley floor"),
    "h": h5io.Variable(("x",), "m", "deposit thickness above the glued surface"),
    "x_release": h5io.Variable(("x_release",), "m", "profile bin centre of the released layer"),
    "h_release": h5io.Variable(("x_release",), "m", "released layer thickness above the glued surface"),
    "grain": h5io.Variable(("grain",), "1", "LAMMPS atom id of a flowing grain"),
    "grain_x": h5io.Variable(("grain",), "m", "final grain centre from the back wall"),
    "grain_y": h5io.Variable(("grain",), "m", "final grain centre above the valley floor"),
    "grain_radius": h5io.Variable(("grain",), "m", "grain radius"),
    "grain_n_release": h5io.Variable(("grain",), "m", "height in the released layer, normal to the slope (strata)"),
    "grain_s_release": h5io.Variable(("grain",), "m", "released position along the slope from its top"),
    "grain_in_deposit": h5io.Variable(("grain",), "1", "1 = in the deposit, 0 = detached"),
}


def write_slide_deposit(case: SlideCase, raw_dir, out_path) -> dict:
    """``raw_dir`` (the published LAMMPS folder) -> ``out_path`` (deposit.h5); returns the metrics."""
    raw = Path(raw_dir)
    d = case.material["d"]
    run = json.loads((raw / "run.json").read_text())
    release, final = read_frame(raw / "release.dump"), read_frame(raw / "final.dump")
    res = measure(release, final, d, case.H, case.theta, x_end_wall=release["xhi"] - d)
    fin, rel = res["final"], res["release"]
    series = read_ave_time(raw / SERIES)
    x_wall = WALL_FACE_D * d
    x_com, y_com = series["x_com"] - x_wall, series["y_com"] - res["y_floor"]
    t_foot, ke_foot = foot_crossing(series["t"], x_com, series["ke_per_mass"], res["x_foot"])
    y_foot = float(np.interp(t_foot, series["t"], y_com)) if math.isfinite(t_foot) else math.nan
    datasets = {
        "time": series["t"], "x_com": x_com, "y_com": y_com, "front": series["toe"] - x_wall,
        "rear": series["tail"] - x_wall, "ke": series["ke_per_mass"],
        "x": fin["xc"], "surface": fin["top"], "h": fin["thick"], "x_release": rel["xc"], "h_release": rel["thick"],
        "grain": fin["ids"], "grain_x": fin["x"], "grain_y": fin["y"], "grain_radius": fin["r"],
        "grain_n_release": res["grain_n_release"], "grain_s_release": res["grain_s_release"],
        "grain_in_deposit": fin["keep"].astype(np.int8),
    }
    attrs = case.attributes()
    predicted = predicted_cpu_seconds(case)
    facts = {**res["metrics"], "cpu_predicted_s": predicted["cpu_s"], "simulated_predicted_s": predicted["simulated_s"],
             "t_foot": t_foot, "ke_foot": ke_foot, "y_com_foot": y_foot,
             "ke_max": float(np.max(series["ke_per_mass"])),
             "dt": time_step(case.material, case.numerics), "loop_s": run["loop_s"], "steps": run["steps"],
             "cpu_s": lammps_cpu_seconds(raw / "log.lammps"),
             "atoms": run["atoms"], "lammps_version": run["lammps_version"], "ranks": run["ranks"],
             "max_overlap_d_measured": run["max_overlap_d"], "deck_sha256": run["deck_sha256"],
             "stop_time": run["at_rest"]["time"], "stop_ke": run["at_rest"]["ke"], "fill_time": run["filled"]["time"],
             "gap_d": GAP_D, "bin_d": BIN_D, "h_min_d": H_MIN_D}
    clash = sorted(set(facts) & set(attrs))
    if clash:
        raise ValueError(f"slide {case.scene}/{case.name}: facts {clash} clash with case parameters")
    attrs.update(facts)
    attrs["attribute_units"] = json.dumps({k: u for k, (u, _n) in METRIC_VARIABLES.items()}, sort_keys=True)
    attrs["attribute_long_names"] = json.dumps({k: n for k, (_u, n) in METRIC_VARIABLES.items()}, sort_keys=True)
    h5io.write_datasets(out_path, datasets, SLIDE_VARIABLES, attrs)
    return res["metrics"]
