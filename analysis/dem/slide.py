"""Finite slide: the slope, the layer, the values of ``lammps_inputs/in.slide.lmp``, the run.

Geometry (x horizontal, y up, metres; gravity vertical during the slide; the deck's box
starts at x = 0):

* the back wall: a stack of touching 1 d glued disks centred on x = d/2 from the top of the
  slope up past the layer (type 2): its face, x = d (:data:`WALL_FACE_D`), is the top of the
  scarp and the origin of every horizontal length of the deposit analysis;
* the slope: a closed row of touching polydisperse glued disks (the incline's base,
  :func:`analysis.dem.packing.base_row`) centred on the line from (d, H) down to the foot
  (x_foot = d + H / tan theta, 0);
* the valley: the same row on y = 0 from the foot to the box end, closed by an end wall of
  1 d disks as high as the top of the layer (no grain rises above its starting height);
* the gate: a stack of 1 d disks normal to the slope from its foot (type 3), deleted at the release;
* the layer: ``grains_for_thickness(thickness_ratio H, H / sin theta)`` flowing grains of the
  incline's law (truncated Gaussian, 0.8-1.2 d) on a square lattice of pitch 1.25 d aligned
  with the slope, between the back wall and the gate.  It settles with gravity normal to the
  slope (the mass is held: nothing drives it downslope), then gravity turns vertical.

The deck decides both stops (layer settled, deposit at rest) and fails otherwise;
:func:`run_slide` then checks the overlaps and publishes the raw folder.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.dem import decks
from analysis.dem.collapse import run_release_deck
from analysis.dem.packing import LATTICE_PITCH, TYPE_BASE, TYPE_FLOW, base_row, grains_for_thickness
from analysis.dem.packing import truncated_gaussian_diameters
from analysis.scenes import SlideCase

TYPE_GATE = 3
WALL_FACE_D = 1.0  # x of the back wall's face [d]: the top of the scarp, origin of horizontal lengths
FILL_MAX_S = 30.0  # the layer settles in well under this [s]
FIRST_ROW_D = 1.3  # lattice rows start this far [d] from the slope line (base radius + grain radius < 1.3 d)
DECK = "in.slide.lmp"
SERIES = "series.txt"


@dataclass(frozen=True)
class Slope:
    """Initial grain positions [m], diameters [m], types and the box [m] of one slide."""

    x: np.ndarray
    y: np.ndarray
    diameter: np.ndarray
    atom_type: np.ndarray
    xhi: float
    ylo: float
    yhi: float
    x_wall: float  # face of the back wall = top of the slope [m]
    x_foot: float  # foot of the slope [m] (box coordinate)
    x_end: float  # face of the end wall [m]
    H: float  # slope height [m]
    theta: float  # slope angle [deg]

    @property
    def n_flow(self) -> int:
        return int(np.count_nonzero(self.atom_type == TYPE_FLOW))

    @property
    def n_atoms(self) -> int:
        return int(self.x.size)


def _stack(x0: float, y0: float, ux: float, uy: float, length: float, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Centres of a line of touching 1 d disks from (x0, y0) along the unit vector (ux, uy) past ``length``."""
    k = np.arange(int(math.ceil(length / d)) + 1)
    return x0 + k * d * ux, y0 + k * d * uy


def slope_packing(case: SlideCase) -> Slope:
    """The overlap-free loose layer, slope, valley, walls and gate of ``case`` (deterministic in its seed)."""
    d = case.material["d"]
    rng = np.random.default_rng(case.seed)
    th = math.radians(case.theta)
    c, s = math.cos(th), math.sin(th)
    H = case.H
    x_wall = WALL_FACE_D * d
    L_s = H / s
    x_foot = x_wall + H / math.tan(th)
    xhi = x_foot + case.valley_length_d * d
    # glued rows: the slope (centres on the slope line), the valley (on y = 0)
    sb, db_s = base_row(L_s, d, rng)
    xv, db_v = base_row(xhi - x_foot, d, rng)
    xs_b, ys_b = x_wall + sb * c, H - sb * s
    # the layer: a lattice aligned with the slope, rows from FIRST_ROW_D d off the slope line
    n_flow = grains_for_thickness(case.h_layer_d * d, L_s, d)
    pitch = LATTICE_PITCH * d
    jitter = 0.02 * d  # inside the 0.05 d free gap of a lattice cell: no overlap
    r_max, clear = 0.6 * d, 0.05 * d
    s_max = L_s - 0.5 * d - r_max - jitter - clear  # the gate's disks (normal to the slope at s = L_s)
    sites_s, sites_n = [], []
    j = 0
    while len(sites_s) < n_flow:
        n = FIRST_ROW_D * d + j * pitch
        s0 = (r_max + jitter + clear - n * s) / c  # right of the back wall's face (a vertical upper end)
        row = s0 + np.arange(int((s_max - s0) // pitch) + 1) * pitch if s_max > s0 else np.empty(0)
        sites_s += row.tolist()
        sites_n += [n] * row.size
        j += 1
        if j > 10_000:
            raise ValueError(f"slide.{case.scene}.H_d: the slope of case {case.name} holds no lattice row")
    ss, nn = np.asarray(sites_s[:n_flow]), np.asarray(sites_n[:n_flow])
    ss += rng.uniform(-jitter, jitter, n_flow)
    nn += rng.uniform(-jitter, jitter, n_flow)
    x, y = x_wall + ss * c + nn * s, H - ss * s + nn * c
    diam = truncated_gaussian_diameters(n_flow, d, rng)
    loose = float(nn.max()) + d  # loose layer thickness normal to the slope
    top = H + loose / c + d  # highest point of the layer (at the back wall)
    xw, yw = _stack(0.5 * d, H, 0.0, 1.0, top - H + d, d)
    xg, yg = _stack(x_foot + d * s, d * c, s, c, loose, d)  # normal to the slope from its foot
    xe, ye = _stack(xhi - 0.5 * d, d, 0.0, 1.0, top, d)
    glued_x = np.concatenate([xs_b, x_foot + xv, xw, xe])
    glued_y = np.concatenate([ys_b, np.zeros_like(xv), yw, ye])
    glued_d = np.concatenate([db_s, db_v, np.full(xw.size + xe.size, d)])
    return Slope(
        x=np.concatenate([glued_x, x, xg]), y=np.concatenate([glued_y, y, yg]),
        diameter=np.concatenate([glued_d, diam, np.full(xg.size, d)]),
        atom_type=np.concatenate([np.full(glued_x.size, TYPE_BASE), np.full(n_flow, TYPE_FLOW),
                                  np.full(xg.size, TYPE_GATE)]),
        xhi=xhi, ylo=-1.0 * d, yhi=max(top, float(yg.max())) + 2.0 * d, x_wall=x_wall, x_foot=x_foot,
        x_end=xhi - d, H=H, theta=case.theta)


def write_data(slope: Slope, path, rho_p: float) -> None:
    """``slope`` as a LAMMPS data file for ``atom_style sphere`` (2-D, unit depth, 3 types)."""
    lines = ["LAMMPS data file: granular layer on a glued slope, valley, walls and gate "
             "(longrunout analysis.dem.slide)", "",
             f"{slope.n_atoms} atoms", "3 atom types", "",
             f"0.0 {float(slope.xhi)!r} xlo xhi", f"{float(slope.ylo)!r} {float(slope.yhi)!r} ylo yhi",
             "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    for i in range(slope.n_atoms):
        lines.append(f"{i + 1} {int(slope.atom_type[i])} {float(slope.diameter[i])!r} {float(rho_p)!r} "
                     f"{float(slope.x[i])!r} {float(slope.y[i])!r} 0.0")
    Path(path).write_text("\n".join(lines) + "\n")


def fill_min_s(slope: Slope, g: float) -> float:
    """Earliest end of the fill [s]: the free fall of the loose layer's top onto the slope, plus 0.5 s."""
    depth = (slope.yhi - slope.H) * math.cos(math.radians(slope.theta))
    return math.sqrt(2 * depth / g) + 0.5


def slide_values(case: SlideCase, slope: Slope, data_file: str = "initial.data") -> dict:
    """Placeholder values of ``in.slide.lmp``: seconds -> steps, angles -> gravity vectors."""
    values = decks._common(case.material, case.numerics)
    dt, g, d = values["dt"], case.material["g"], case.material["d"]
    th = math.radians(case.theta)
    t_fill = fill_min_s(slope, g)
    fill_max_steps = decks.steps(FILL_MAX_S + t_fill, dt)
    slide_max_steps = decks.steps(case.slide_max_s, dt)
    series_every = decks.steps(case.outputs["series_every_s"], dt)
    out = case.outputs
    values.update(
        scene=case.scene, case=case.name, H_d=case.H_d, theta=case.theta, thickness_ratio=case.thickness_ratio,
        n_flow=slope.n_flow, data_file=data_file,
        fill_gx=round(-math.sin(th), 12), fill_gy=round(-math.cos(th), 12),
        ke_rest=case.ke_rest_gd * g * d,
        fill_min_s=round(t_fill, 3), fill_max_s=round(FILL_MAX_S + t_fill, 3), fill_max_steps=fill_max_steps,
        rest_min_s=round(case.rest_min_s, 6), slide_max_s=case.slide_max_s, slide_max_steps=slide_max_steps,
        check_every=max(1, min(series_every, decks.steps(0.05, dt))),
        series_every=series_every,
        # overlap snapshots spread over the fall and spreading, 8 sqrt(H/g), then at the same interval
        overlap_every=decks.steps(min(case.slide_max_s, 8.0 * math.sqrt(case.H / g)) / out["overlap_checks"], dt),
        thermo_every=max(1, (fill_max_steps + slide_max_steps) // decks.THERMO_LINES),
        x_foot=round(slope.x_foot, 9), x_end=round(slope.x_end, 9),
        dumps=out["dumps_every_s"] is not None,
    )
    if values["dumps"]:
        values["dump_every"] = decks.steps(out["dumps_every_s"], dt)
    return values


def check_numerics(config: dict, cases) -> list[str]:
    """The stability map's check of each slide's fidelity at its layer thickness
    (:func:`analysis.dem.stability.check_numerics`): refused naming the scene unless
    ``allow_unstable: true`` (then a loud warning).  The impacts at the foot of the slope are
    not part of the map's criteria: every run checks its largest overlap."""
    from analysis.dem import stability
    from analysis.scenes import refuse_or_warn

    problems, seen = [], set()
    for c in cases:
        key = (c.scene, c.fidelity, c.h_layer_d)
        if key in seen:
            continue
        seen.add(key)
        num, mat = c.numerics, c.material
        for text in stability.check_numerics(num["E"], num["dt_factor"], c.h_layer_d, num["max_overlap_d"],
                                             d=mat["d"], rho_p=mat["rho_p"], g=mat["g"]):
            problems.append(f"slide.{c.scene} (fidelity '{c.fidelity}', layer of {c.h_layer_d:g} d, case {c.name}): "
                            f"{text}")
    return refuse_or_warn(config, problems, "slide settings outside the measured stable region", "",
                          "allow_unstable")


def write_initial(case: SlideCase, data_out, deck_out) -> dict:
    """Write the loose layer on the slope (LAMMPS data) and the rendered slide deck of ``case``."""
    slope = slope_packing(case)
    write_data(slope, data_out, case.material["rho_p"])
    Path(deck_out).write_text(decks.render(DECK, slide_values(case, slope)))
    return {"n_flow": slope.n_flow, "n_atoms": slope.n_atoms, "xhi": slope.xhi, "x_wall": slope.x_wall,
            "x_foot": slope.x_foot, "x_end": slope.x_end}


def run_slide(case: SlideCase, deck, data, out_dir, ranks=1, mpi="mpirun", log=None) -> dict:
    """Run the slide deck; check the series, the stop and the overlaps; publish ``out_dir``.

    ``out_dir`` then holds release.dump (the settled layer), final.dump (the deposit at rest),
    series.txt (COM, toe and tail), overlap.dump, log.lammps and run.json.
    """
    return run_release_deck(case, deck, data, out_dir, kind="slide", mass="layer", deck_name=DECK,
                            ranks=ranks, mpi=mpi, log=log)
