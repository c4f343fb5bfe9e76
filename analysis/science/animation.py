"""An animation of the grains: the layer on the slope and on the flat plane, from the per-atom dump.

Reads ``results/<scene>/<case>/lammps/dump.lammpstrj`` (a scene with ``outputs.dumps_every_s``)
through MDAnalysis (:func:`analysis.dem.grains.open_dump`) and ``com.h5`` of the same case, and
writes a GIF with matplotlib's ``PillowWriter``: each frame draws every grain at its own radius in
the periodic cell, coloured by its downslope velocity vx [m/s] on one colour scale for the whole
film, above the COM velocity v_COM(t) [m/s] of ``com.h5`` with a marker at the frame's time.  The
frames are the dump's, subsampled evenly to at most ``max_frames``; the frame of the slope -> flat
switch step (the deck writes one: ``lammps_inputs/in.flow.lmp``) and the last frame are always
kept.  The file is kept under ``max_bytes``: the resolution is lowered (``DPI_STEPS``) until it
fits, and a film that does not fit at the lowest is an error naming ``max_frames``.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from analysis.dem.grains import open_dump
from analysis.dem.packing import TYPE_BASE
from analysis.post import h5io
from analysis.science.grain_pictures import draw_grains, read_frame

MAX_FRAMES = 60          # frames of the film (the dump's, subsampled)
FPS = 4                  # frames per second of the GIF
MAX_BYTES = 3_000_000    # size limit of the GIF [bytes]
DPI_STEPS = (80, 60, 45, 34)


def frame_indices(times_s, keep_s=(), max_frames: int = MAX_FRAMES) -> list[int]:
    """Indices of at most ``max_frames`` frames, evenly spread over ``times_s`` [s], always with the
    first and last frames and the frames nearest each time of ``keep_s`` (sorted, no repeats)."""
    times = np.asarray(times_s, float)
    if times.size == 0:
        raise ValueError("the dump has no frame")
    if max_frames < 2 + len(keep_s):
        raise ValueError(f"max_frames = {max_frames}: at least {2 + len(keep_s)} frames (first, last and kept)")
    keep = {0, times.size - 1} | {int(np.argmin(np.abs(times - t))) for t in keep_s}
    if times.size <= max_frames:
        return list(range(times.size))
    for m in range(max_frames, 1, -1):  # the densest even spacing that fits with the kept frames
        chosen = sorted(keep | set(np.linspace(0, times.size - 1, m).round().astype(int).tolist()))
        if len(chosen) <= max_frames:
            break
    return chosen


def _stage_text(t: float, t_switch: float | None, theta: float, dt: float) -> str:
    if t_switch is None:
        return f"on the slope, θ = {theta:g}°"
    if abs(t - t_switch) <= 0.5 * dt:
        return f"at the switch from the slope (θ = {theta:g}°) to the flat plane"
    return f"on the slope, θ = {theta:g}°" if t < t_switch else "on the flat plane"


def layer_animation(dump_path, com_path, gif_path, max_frames: int = MAX_FRAMES, fps: int = FPS,
                    max_bytes: int = MAX_BYTES) -> dict:
    """Write the GIF (module docstring) atomically; returns ``{"frames", "dpi", "bytes"}``."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    com, attrs = h5io.read(com_path)
    dt = float(attrs["dt"])
    t_switch = float(attrs["switch_time"]) if "switch_time" in attrs else None
    universe = open_dump(dump_path, dt=dt)
    times = np.array([ts.time for ts in universe.trajectory])
    idx = frame_indices(times, [] if t_switch is None else [t_switch], max_frames)
    frames = [read_frame(universe, i) for i in idx]
    vmax = max(float(np.percentile(f["vx"][f["type"] != TYPE_BASE], 99.5)) for f in frames)
    vmax = vmax if vmax > 0 else 1.0
    width = max(float(f["x"].max() - f["x"].min()) for f in frames)
    height = max(float(f["y"].max() - f["y"].min()) for f in frames)
    aspect = height / max(width, 1e-9)
    pad = max(float(f["radius"].max()) for f in frames)
    xlim = (min(float(f["x"].min()) for f in frames) - pad, max(float(f["x"].max()) for f in frames) + pad)
    ylim = (min(float(f["y"].min()) for f in frames) - pad, max(float(f["y"].max()) for f in frames) + pad)
    theta = float(attrs["theta"])
    label = (f"{attrs.get('scene', '?')}/{attrs.get('case', '?')}: h = {float(attrs['h_d']):g} d, "
             f"width {float(attrs['width_d']):g} d, seed {attrs.get('seed', '?')}")

    fig = plt.figure(figsize=(5.6, 1.6 + 4.4 * aspect + 1.3), layout="constrained")
    grid = fig.add_gridspec(2, 1, height_ratios=[4.4 * aspect, 1.3])
    ax, axv = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    t, v = np.asarray(com["time"], float), np.asarray(com["v_com"], float)
    axv.plot(t, v, color="0.3", lw=1.0)
    if t_switch is not None:
        axv.axvline(t_switch, color="C3", lw=0.8, ls="--", label="switch to the flat plane")
        axv.legend(fontsize=7, loc="upper left", frameon=False)
    (marker,) = axv.plot([], [], "o", color="C3", ms=5)
    axv.set_xlabel("t [s]", fontsize=8)
    axv.set_ylabel(r"$v_{COM}$ [m/s]", fontsize=8)
    axv.tick_params(labelsize=7)
    axv.grid(alpha=0.3)
    grains = draw_grains(ax, frames[0], vmax)
    ax.set_xlabel("x in the periodic cell [m]", fontsize=8)
    ax.set_ylabel("height [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    fig.colorbar(grains, ax=ax, label=r"$v_x$ [m/s]", location="right", shrink=0.8)
    fig.suptitle(label, fontsize=8)

    def update(k):
        f = frames[k]
        for coll in list(ax.collections):
            coll.remove()
        draw_grains(ax, f, vmax)
        ax.set_xlim(*xlim)  # one frame for the whole film (the layer dilates as it flows)
        ax.set_ylim(*ylim)
        ax.set_title(f"{_stage_text(f['time'], t_switch, theta, dt)}\nt = {f['time']:.2f} s", fontsize=9)
        marker.set_data([f["time"]], [float(np.interp(f["time"], t, v))])
        return []

    gif_path = Path(gif_path)
    gif_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = gif_path.with_name(f".{gif_path.stem}.tmp{gif_path.suffix}")
    try:
        for dpi in DPI_STEPS:
            FuncAnimation(fig, update, frames=len(frames), blit=False).save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
            size = tmp.stat().st_size
            if size <= max_bytes:
                os.replace(tmp, gif_path)
                return {"frames": len(frames), "dpi": dpi, "bytes": size}
        raise ValueError(f"{gif_path.name}: {size} bytes at {DPI_STEPS[-1]} dpi, above the {max_bytes}-byte limit: "
                         f"lower max_frames (now {max_frames})")
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)
