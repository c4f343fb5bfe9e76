# Field-data comparison (Parez & Aharonov 2015, Sec. 3.2, Figs. 6-7): the runout law
# Eq. 24 against 49 Canadian rock avalanches (Mitchell, McDougall et al., Landslides 2020;
# PRE-RA repository, GPL-3.0: see data/field/SOURCE.md).  No LAMMPS, seconds of CPU.
#   snakemake -j1 field_figures
# FIELD_TARGETS lists its outputs (for `rule all`).
from pathlib import Path

from analysis.science.field import DEFAULT_ALPHA_THR as FIELD_ALPHA_THR, DEFAULT_MU0 as FIELD_MU0

FIELD_TABLE = Path(workflow.basedir) / "data/field/canadian_rock_avalanches.csv"


rule field_figures:
    input:
        table=FIELD_TABLE,
        code=[Path(workflow.basedir) / "analysis" / "science" / name for name in ("field.py", "field_figures.py")],
    output:
        fig6=report(
            "results/figures/fig6_runout_vs_volume.png",
            caption="../report/fig6.rst",
            category="Figure 6",
        ),
        fig7=report(
            "results/figures/fig7_heim_ratio_vs_volume.png",
            caption="../report/fig7.rst",
            category="Figure 7",
        ),
        csv="results/tables/field_runout_errors.csv",
        md="results/tables/field_runout_errors.md",
    log:
        "logs/field/field_figures.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        # The paper's values; the config schema has no key for them (see analysis/science/field.py).
        mu0=FIELD_MU0,
        alpha_thr=FIELD_ALPHA_THR,
    script:
        "../scripts/field_figures.py"


# The outputs of rule field_figures (figures 6-7 and the error table), for `rule all`.
FIELD_TARGETS = list(rules.field_figures.output)
