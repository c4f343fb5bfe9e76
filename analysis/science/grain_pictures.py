"""Pictures of the grains themselves: one dump frame per panel, disks coloured by velocity.

Reads the per-atom dump a scene writes when it asks for ``outputs.dumps_every_s``
(``results/<scene>/<case>/lammps/dump.lammpstrj``, columns ``id type x y z vx vy vz
radius``) through MDAnalysis (:func:`analysis.dem.grains.open_dump`), and draws each
grain as a disk of its own radius, coloured by its downslope velocity vx [m/s].
Base grains (type 2), when a dump holds them, are drawn grey.  Positions are in the periodic cell (wrapped),
as LAMMPS writes them; heights are above the lower box edge.
"""
from __future__ import annotations

import numpy as np
from matplotlib.collections import EllipseCollection

from analysis.dem.grains import open_dump
from analysis.dem.packing import TYPE_BASE


def read_frame(universe, index: int) -> dict[str, np.ndarray]:
    """Positions [m], radii [m], vx [m/s], types and time [s] of dump frame ``index``."""
    ts = universe.trajectory[index]
    return {
        "x": universe.atoms.positions[:, 0].astype(float),
        "y": universe.atoms.positions[:, 1].astype(float),
        "vx": universe.atoms.velocities[:, 0].astype(float),
        "radius": np.asarray(ts.data["radius"], dtype=float),
        "type": universe.atoms.types.astype(int),
        "time": float(ts.time),
    }


def frame_nearest(universe, time_s: float) -> int:
    """Index of the dump frame closest to ``time_s`` [s] (never past the last frame)."""
    times = np.array([ts.time for ts in universe.trajectory])
    return int(np.argmin(np.abs(times - time_s)))


def frame_caption(label: str, frame_time_s: float, wanted_s: float, dt_s: float) -> str:
    """Panel title: the label, then the frame's own time [s] and step; a frame more than half a
    step from the time asked for says so (the nearest dump frame, not the state asked for)."""
    step = int(round(frame_time_s / dt_s))
    text = f"{label}\nt = {frame_time_s:.4f} s (step {step})"
    if abs(frame_time_s - wanted_s) > 0.5 * dt_s:
        text += f": the dump frame nearest {wanted_s:.4f} s"
    return text


def draw_grains(ax, frame: dict, vmax: float, cmap="viridis"):
    """Draw one frame on ``ax`` (data units = metres); returns the flowing grains' collection."""
    base = frame["type"] == TYPE_BASE
    offsets = np.column_stack([frame["x"], frame["y"]])
    size = 2.0 * frame["radius"]
    grains = EllipseCollection(size[~base], size[~base], 0.0, units="xy", offsets=offsets[~base],
                               offset_transform=ax.transData, cmap=cmap, linewidths=0)
    grains.set_array(frame["vx"][~base])
    grains.set_clim(0.0, vmax)
    ax.add_collection(grains)
    ax.add_collection(EllipseCollection(size[base], size[base], 0.0, units="xy", offsets=offsets[base],
                                        offset_transform=ax.transData, facecolors="0.55", linewidths=0))
    pad = float(frame["radius"].max())
    ax.set_xlim(float(frame["x"].min()) - pad, float(frame["x"].max()) + pad)
    ax.set_ylim(float(frame["y"].min()) - pad, float(frame["y"].max()) + pad)
    ax.set_aspect("equal")
    return grains


def grain_figure(dump_path, dt_s: float, times_s: dict[str, float], title: str = ""):
    """One panel per ``{label: time [s]}`` (nearest dump frame, its title saying whether it is the
    frame of that very step: :func:`frame_caption`), one colour scale in a bar below the panels.

    ``dt_s`` is the LAMMPS time step, so that MDAnalysis's frame times are seconds.
    Returns the matplotlib Figure.
    """
    import matplotlib.pyplot as plt

    universe = open_dump(dump_path, dt=dt_s)
    frames = {label: read_frame(universe, frame_nearest(universe, t)) for label, t in times_s.items()}
    vmax = max(float(np.percentile(f["vx"][f["type"] != TYPE_BASE], 99.5)) for f in frames.values())
    vmax = vmax if vmax > 0 else 1.0
    height = max(float(f["y"].max() - f["y"].min()) for f in frames.values())
    width = max(float(f["x"].max() - f["x"].min()) for f in frames.values())
    # constrained layout keeps the titles, the figure title and the colour bar (below) apart
    fig, axes = plt.subplots(len(frames), 1, figsize=(7.0, 2.0 + 6.0 * len(frames) * height / max(width, 1e-9)),
                             squeeze=False, layout="constrained")
    for ax, (label, frame) in zip(axes[:, 0], frames.items()):
        grains = draw_grains(ax, frame, vmax)
        ax.set_title(frame_caption(label, frame["time"], times_s[label], dt_s), fontsize=9)
        ax.set_ylabel("height [m]")
    axes[-1, 0].set_xlabel("x in the periodic cell [m]")
    fig.colorbar(grains, ax=axes[:, 0].tolist(), label=r"$v_x$ [m/s]", location="bottom", shrink=0.6, aspect=40)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def make_grain_picture(dump_path, com_path, figure_path) -> None:
    """The case's layer at the slope->flat switch and at the flat-plane stop (Figure: grains).

    Times come from the case's ``com.h5``: the switch time (attribute ``switch_time`` if
    recorded, else the last slope sample) and the last sample of the series.  The flow deck
    writes a dump frame at the switch step itself (``lammps_inputs/in.flow.lmp``), so the first
    panel is the exact state at the switch; the stop is shown by the dump frame nearest it
    (each panel's title gives its frame's own time and step).
    """
    from analysis.post import h5io

    com, attrs = h5io.read(com_path)
    stage = np.asarray(com["stage"])
    t = np.asarray(com["time"])
    t_switch = float(attrs["switch_time"]) if "switch_time" in attrs else float(t[stage == 1][-1])
    fig = grain_figure(dump_path, float(attrs["dt"]),
                       {"on the slope, at the switch to the flat plane": t_switch,
                        f"on the flat plane, at rest (|v_COM| < v_stop at {float(t[-1]):.4f} s)": float(t[-1])},
                       title=f"h = {float(attrs['h_d']):g} d, θ = {float(attrs['theta']):g}°, "
                             f"width {float(attrs['width_d']):g} d, seed {attrs.get('seed', '?')}")
    save_figure(fig, figure_path)


def save_figure(fig, path) -> None:
    """Save atomically (temporary name, then rename)."""
    import os
    from pathlib import Path

    import matplotlib.pyplot as plt

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=150, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
