"""Shim: field table -> Figures 6-7 and the runout error table (analysis.science.field_figures.field_outputs)."""
import sys; sys.path.insert(0, snakemake.scriptdir)  # noqa: E702,F821
from _log import logged  # noqa: E402

from analysis.science.field_figures import field_outputs  # noqa: E402

with logged(snakemake):  # noqa: F821
    field_outputs(
        snakemake.input.table,  # noqa: F821
        snakemake.output.fig6,  # noqa: F821
        snakemake.output.fig7,  # noqa: F821
        snakemake.output.csv,  # noqa: F821
        snakemake.output.md,  # noqa: F821
        mu0=snakemake.params.mu0,  # noqa: F821
        alpha_thr=snakemake.params.alpha_thr,  # noqa: F821
    )
