"""Shim: raw LAMMPS output of one case -> HDF5 (analysis.post.to_hdf5.com_series)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.post.to_hdf5 import com_series  # noqa: E402

with logged(snakemake):  # noqa: F821
    com_series(snakemake.params.case, snakemake.input.raw, snakemake.input.layer, snakemake.output[0])  # noqa: F821
