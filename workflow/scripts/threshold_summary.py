"""Shim: the outcomes of every threshold case -> tables, fits, flow rule and figure."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.threshold_report import write_report  # noqa: E402

sm = snakemake  # noqa: F821
with logged(sm):
    print(write_report([f"{p}/outcome.json" for p in sm.input.raw], sm.input.fig3, sm.input.calibration,
                       {key: getattr(sm.output, key) for key in ("cases", "points", "thresholds", "flow_rule_cases",
                                                                 "fits", "summary", "figure")},
                       benchmarks=sm.params.benchmarks, predicted_cpu_s=sm.params.predicted_cpu_s))
