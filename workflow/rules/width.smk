# Width convergence of the steady incline flows (issue 18 item 5, docs/calibration.md "Width convergence"):
# the scenes named width_* run one layer at several periodic widths, seeds each, until steady; the table
# compares every width with the widest and the calibration's 48 d with the figures' 96 d.
#   snakemake -j2 width_convergence --configfile config/width.yaml
# WIDTH_TARGETS lists its outputs when the config has width_* scenes (for `rule all`), else nothing.
WIDTH_CASES = [c for c in CASES.values() if c.scene.startswith("width_") and _has_profiles(c)]
WIDTH_OUT = {key: f"results/width/width_convergence.{key}" for key in ("csv", "md", "png", "json")}
WIDTH_TARGETS = list(WIDTH_OUT.values()) if WIDTH_CASES else []


rule width_convergence:
    input:
        com=case_paths(WIDTH_CASES, "com.h5"),
        profiles=case_paths(WIDTH_CASES, "profiles.h5"),
        # the calibration's nu (h_flow of u_b) and its quoted errors (tracked files of the paper's run)
        rheology=Path(workflow.basedir) / "docs" / "paper" / "rheology.json",
        calibration=Path(workflow.basedir) / "docs" / "paper" / "tables" / "calibration_ensemble.csv",
    output:
        csv=WIDTH_OUT["csv"],
        md=WIDTH_OUT["md"],
        png=report(WIDTH_OUT["png"], caption="../report/width_convergence.rst", category="Calibration"),
        json=WIDTH_OUT["json"],
    log:
        "logs/science/width_convergence.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        provenance=provenance_of(WIDTH_CASES),
    script:
        "../scripts/width_convergence.py"
