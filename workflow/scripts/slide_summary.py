"""Shim: the deposits of every slide scene -> ensemble table, Eqs. 22-24 rows, figures."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.slide import summarize_slides  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    print(summarize_slides(sm.input.deposits, sm.input.rheology, sm.output, full_sweep_json=sm.input.full_sweep))
