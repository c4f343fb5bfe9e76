"""Shim: raw LAMMPS output of one slide -> deposit.h5."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.post.slide import write_slide_deposit  # noqa: E402

with logged(snakemake):  # noqa: F821
    print(write_slide_deposit(snakemake.params.case, snakemake.input.raw, snakemake.output[0]))  # noqa: F821
