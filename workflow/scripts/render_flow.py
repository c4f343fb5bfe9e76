"""Shim: render the flow deck of one case."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.dem.simulate import render_flow  # noqa: E402

with logged(snakemake):  # noqa: F821
    render_flow(snakemake.params.case, snakemake.input.layer, snakemake.output.deck)  # noqa: F821
