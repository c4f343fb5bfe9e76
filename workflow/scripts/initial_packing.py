"""Shim: overlap-free loose packing + settle deck for one packing."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.simulate import write_initial_packing  # noqa: E402

with logged(snakemake):  # noqa: F821
    print(write_initial_packing(snakemake.params.case, snakemake.output.data, snakemake.output.deck))  # noqa: F821
