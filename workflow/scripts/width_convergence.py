"""Shim: the width_* scenes' steady flows -> width convergence table, figure and headline numbers
(analysis.science.width_convergence.make_width_convergence)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.width_convergence import make_width_convergence  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    res = make_width_convergence(list(sm.input.com), list(sm.input.profiles), sm.output.csv, sm.output.md,
                                 sm.output.png, sm.output.json, rheology=sm.input.rheology,
                                 calibration=sm.input.calibration)
    for scene, s in res["scenes"].items():
        print(scene, s["n_seeds"], s["systematic_48_vs_96_pct"], s["systematic_48_vs_96_half95_pct"],
              s["systematic_vs_quoted_error"], s["convergence"], sep=" | ")
