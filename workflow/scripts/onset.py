"""Shim: the onset of flow near h_stop, table and figure (analysis.science.onset.make_onset)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.onset import make_onset  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    for r in make_onset(list(sm.input.com), list(sm.input.profiles), sm.input.rheology, sm.output.figure,
                        sm.output.csv, sm.output.md):
        print(r)
