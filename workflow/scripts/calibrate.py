"""Shim: steady cases -> rheology.json, calibration tables and figure (analysis.science.figures.make_calibration),
then the theory's rheology.json from the config's `calibration` (analysis.science.calibration.sources)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.calibration.sources import write_theory_rheology  # noqa: E402
from analysis.science.figures import make_calibration  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    make_calibration(list(sm.input.com), list(sm.input.profiles), sm.output.rheology, sm.output.figure,
                     sm.output.table, in_fit=list(sm.params.in_fit), ensemble_csv=sm.output.ensemble,
                     check_csv=sm.output.check_csv, check_md=sm.output.check_md)
    cfg = dict(sm.params.calibration)
    if list(sm.input.shear):  # the plane-shear file as the rule found it (an absolute path)
        cfg["shear_rheology"] = str(sm.input.shear[0])
    write_theory_rheology(sm.output.rheology, sm.output.theory, cfg, g=float(sm.params.g))
