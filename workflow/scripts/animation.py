"""Shim: a GIF of the layer on the slope and on the flat plane, from the dump (analysis.science.animation)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from pathlib import Path  # noqa: E402

from _log import logged  # noqa: E402

from analysis.science.animation import layer_animation  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    print(layer_animation(Path(sm.input.raw) / "dump.lammpstrj", sm.input.com, sm.output.gif,
                          max_frames=sm.params.max_frames, fps=sm.params.fps, max_bytes=sm.params.max_bytes))
