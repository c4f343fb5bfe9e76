# Science: calibration of mu(I) from the steady scene and Figures 3-5 of the paper
# (DEM against theory).  Every target is asked for only when the scenes it needs are
# in the config: `science_outputs()` lists them (add it to `rule all`).  Which case
# feeds which figure: select_cases in common.smk.


SCIENCE = select_cases(CASES.values())
SCIENCE_DEC = [SCIENCE["deceleration"]] if SCIENCE["deceleration"] is not None else []
science_outputs = lambda: science_targets(SCIENCE)  # noqa: E731


rule calibrate:
    input:
        com=case_paths(SCIENCE["steady"], "com.h5"),
        profiles=case_paths(SCIENCE["steady"], "profiles.h5"),
    params:
        provenance=provenance_of(SCIENCE["steady"]),
    output:
        rheology="results/calibration/rheology.json",
        table="results/tables/calibration_cases.csv",
        figure=report("results/figures/mu_of_I.png", caption="../report/mu_of_I.rst", category="Calibration"),
    conda:
        "../envs/longrunout.yaml"
    log:
        "logs/science/calibrate.log",
    localrule: True
    script:
        "../scripts/calibrate.py"


rule fig3:
    input:
        com=case_paths(SCIENCE["acceleration"], "com.h5"),
        rheology="results/calibration/rheology.json",
    params:
        provenance=provenance_of(SCIENCE["acceleration"] + SCIENCE["steady"]),
    output:
        figure=report("results/figures/fig3_com_velocity.png", caption="../report/fig3.rst", category="Figure 3"),
        csv="results/tables/fig3_errors.csv",
        md="results/tables/fig3_errors.md",
    conda:
        "../envs/longrunout.yaml"
    log:
        "logs/science/fig3.log",
    localrule: True
    script:
        "../scripts/fig_com_velocity.py"


rule fig4:
    input:
        com=case_paths(SCIENCE_DEC, "com.h5"),
        profiles=case_paths(SCIENCE_DEC, "profiles.h5"),
        rheology="results/calibration/rheology.json",
    params:
        provenance=provenance_of(SCIENCE_DEC + SCIENCE["steady"]),
    output:
        figure=report("results/figures/fig4_flat_profiles.png", caption="../report/fig4.rst", category="Figure 4"),
    conda:
        "../envs/longrunout.yaml"
    log:
        "logs/science/fig4.log",
    localrule: True
    script:
        "../scripts/fig_flat_profiles.py"


rule fig5:
    input:
        com=case_paths(SCIENCE["runout"], "com.h5"),
        rheology="results/calibration/rheology.json",
    params:
        provenance=provenance_of(SCIENCE["runout"] + SCIENCE["steady"]),
    output:
        figure=report("results/figures/fig5_flat_distance.png", caption="../report/fig5.rst", category="Figure 5"),
        csv="results/tables/fig5_runout.csv",
        md="results/tables/fig5_runout.md",
    conda:
        "../envs/longrunout.yaml"
    log:
        "logs/science/fig5.log",
    localrule: True
    script:
        "../scripts/fig_flat_distance.py"
