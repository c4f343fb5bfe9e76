"""Shim: the deposits of every collapse scene -> ensemble table, comparison with the literature, figure."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.spreading import summarize_collapses  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    print(summarize_collapses(sm.input.deposits, sm.output.summary, sm.output.md, sm.output.cases, sm.output.figure,
                              sm.output.pictures, sm.output.fidelity_csv, sm.output.fidelity_md))
