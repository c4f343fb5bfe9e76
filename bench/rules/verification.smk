# Verification studies: does the code compute what the paper's model says?
# (restitution of the contact law, equivalence of the two pair styles, accuracy
# of the analytic approximations).  Performance studies: rules/performance.smk.

STUDIES = SUITE.studies
MATERIAL = SUITE.project["material"]


if "restitution" in STUDIES:

    rule restitution:
        output:
            csv="results/restitution.csv",
        log:
            "raw/logs/restitution.log",
        conda:
            CONDA_ENV
        params:
            step="lrobench.verification.restitution:restitution_csv",
            kwargs={"material": MATERIAL, **STUDIES["restitution"]},
        script:
            STEP


if "pair_style" in STUDIES:

    rule pair_style_collisions:
        output:
            csv="results/pair_style_collisions.csv",
        log:
            "raw/logs/pair_style_collisions.log",
        conda:
            CONDA_ENV
        params:
            step="lrobench.verification.pair_style:collisions_csv",
            kwargs={"material": MATERIAL, "collisions": STUDIES["pair_style"]["collisions"]},
        script:
            STEP

    rule pair_style_layer:
        input:
            records=group_records("pair_style"),
        output:
            csv="results/pair_style_layer.csv",
        log:
            "raw/logs/pair_style_layer.log",
        conda:
            CONDA_ENV
        params:
            step="lrobench.verification.pair_style:layer_csv",
            kwargs={"material": MATERIAL},
        script:
            STEP


if "theory_accuracy" in STUDIES:

    rule theory_accuracy:
        output:
            doc=f"{SUITE.docs_dir}/theory_accuracy.md",
        log:
            "raw/logs/theory_accuracy.log",
        localrule: True
        conda:
            CONDA_ENV
        params:
            step="lrobench.verification.theory_accuracy:theory_accuracy_doc",
        script:
            STEP
