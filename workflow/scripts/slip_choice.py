"""Shim: the slip law of the figures chosen by held-out prediction (analysis.science.slip_choice.figure_rheology)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.slip_choice import figure_rheology  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    ch = figure_rheology(sm.input.theory, list(sm.input.com), sm.output.rheology, sm.output.csv, sm.output.md)
    print(ch["chosen"], ch["reason"])
