"""Shim: run the flow deck of one case (LAMMPS, MPI ranks from resources)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.simulate import run_flow  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm) as log:
    print(run_flow(sm.params.case, sm.input.deck, sm.input.restart, sm.output.raw,
                   ranks=sm.resources.tasks, mpi=sm.resources.mpi, log=log))
