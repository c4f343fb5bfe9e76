"""Shim: the grains at the slope->flat switch and at rest, coloured by vx (analysis.science.grain_pictures)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from pathlib import Path  # noqa: E402

from _log import logged  # noqa: E402

from analysis.science.grain_pictures import make_grain_picture  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    make_grain_picture(Path(sm.input.raw) / "dump.lammpstrj", sm.input.com, sm.output.figure)
