"""Shim: run the settle deck of one packing (LAMMPS, MPI ranks from resources)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.simulate import settle  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm) as log:
    layer = settle(sm.params.case, sm.input.deck, sm.input.data, sm.output.restart, sm.output.dump,
                   sm.output.layer, ranks=sm.resources.tasks, mpi=sm.resources.mpi, log=log)
    print(layer)
