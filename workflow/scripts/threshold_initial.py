"""Shim: the loose layer (LAMMPS data) and the threshold deck of one case."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.threshold import write_initial  # noqa: E402

with logged(snakemake):  # noqa: F821
    print(write_initial(snakemake.params.case, snakemake.output.data, snakemake.output.deck))  # noqa: F821
