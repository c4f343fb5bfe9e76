"""Shim: run the threshold deck of one case (settle, protocol, outcome decided in LAMMPS; enforced)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.threshold import run_threshold  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm) as log:
    print(run_threshold(sm.params.case, sm.input.deck, sm.input.data, sm.output.raw,
                        ranks=sm.resources.tasks, mpi=sm.resources.mpi, log=log))
