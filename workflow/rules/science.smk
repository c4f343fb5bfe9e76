# Science: calibration of mu(I) from the steady scene and Figures 3-5 of the paper
# (DEM against theory).  Every target is asked for only when the scenes it needs are
# in the config: `science_outputs()` lists them (the lead adds it to `rule all`).
# Uses CASES and case_outputs() from common.smk.

SCIENCE_LOGS = "logs/science"


def scene_cases(scene):
    """Cases of one scene, in config order (empty if the scene is not configured)."""
    return [c for (s, _), c in CASES.items() if s == scene]


def _com(cases):
    return [f"results/{c.scene}/{c.name}/com.h5" for c in cases]


def _profiles(cases):
    return [f"results/{c.scene}/{c.name}/profiles.h5" for c in cases]


def steady_cases():
    """Steady cases that write depth profiles (needed for the calibration)."""
    return [c for c in scene_cases("steady") if f"results/{c.scene}/{c.name}/profiles.h5" in case_outputs(c)]


def runout_cases():
    """Every slope+flat case with a slope length (runout and deceleration scenes): Figure 5 points."""
    return [c for scene in ("runout", "deceleration") for c in scene_cases(scene) if c.has_flat and c.H_com is not None]


def deceleration_case():
    """The thickest deceleration case with profiles (Figure 4), or None."""
    cases = [c for c in scene_cases("deceleration")
             if c.has_flat and f"results/{c.scene}/{c.name}/profiles.h5" in case_outputs(c)]
    return max(cases, key=lambda c: (c.h_d, c.H_com or 0.0)) if cases else None


def provenance_of(cases):
    """Which config produced a figure, for its report caption (a params entry)."""
    parts = []
    for scene in dict.fromkeys(c.scene for c in cases):
        cs = [c for c in cases if c.scene == scene]
        fids = {c.fidelity: c.numerics for c in cs}
        fid = "; ".join(
            f"fidelity '{name}' (E = {num.get('E', 'default')} Pa, dt_factor {num.get('dt_factor', 'default')})"
            for name, num in fids.items()
        )
        parts.append(f"scene '{scene}' [{', '.join(c.name for c in cs)}], {fid}")
    return "; ".join(parts) or "no cases"


def science_outputs():
    """Figure and table paths for the scenes present (all need the steady calibration)."""
    steady = steady_cases()
    if len({c.theta for c in steady}) < 2:
        return []
    out = ["results/calibration/rheology.json", "results/figures/mu_of_I.png"]
    if scene_cases("acceleration"):
        out += ["results/figures/fig3_com_velocity.png", "results/tables/fig3_errors.csv",
                "results/tables/fig3_errors.md"]
    if deceleration_case() is not None:
        out += ["results/figures/fig4_flat_profiles.png"]
    if runout_cases():
        out += ["results/figures/fig5_flat_distance.png", "results/tables/fig5_runout.csv",
                "results/tables/fig5_runout.md"]
    return out


rule calibrate:
    input:
        com=lambda wc: _com(steady_cases()),
        profiles=lambda wc: _profiles(steady_cases()),
    params:
        provenance=lambda wc: provenance_of(steady_cases()),
    output:
        rheology="results/calibration/rheology.json",
        table="results/tables/calibration_cases.csv",
        figure=report("results/figures/mu_of_I.png", caption="../report/mu_of_I.rst", category="Calibration"),
    conda:
        "../envs/longrunout.yaml"
    log:
        f"{SCIENCE_LOGS}/calibrate.log",
    localrule: True
    script:
        "../scripts/calibrate.py"


rule fig3:
    input:
        com=lambda wc: _com(scene_cases("acceleration")),
        rheology="results/calibration/rheology.json",
    params:
        provenance=lambda wc: provenance_of(scene_cases("acceleration") + steady_cases()),
    output:
        figure=report("results/figures/fig3_com_velocity.png", caption="../report/fig3.rst", category="Figure 3"),
        csv="results/tables/fig3_errors.csv",
        md="results/tables/fig3_errors.md",
    conda:
        "../envs/longrunout.yaml"
    log:
        f"{SCIENCE_LOGS}/fig3.log",
    localrule: True
    script:
        "../scripts/fig_com_velocity.py"


rule fig4:
    input:
        com=lambda wc: _com([deceleration_case()]),
        profiles=lambda wc: _profiles([deceleration_case()]),
        rheology="results/calibration/rheology.json",
    params:
        provenance=lambda wc: provenance_of([deceleration_case()] + steady_cases()),
    output:
        figure=report("results/figures/fig4_flat_profiles.png", caption="../report/fig4.rst", category="Figure 4"),
    conda:
        "../envs/longrunout.yaml"
    log:
        f"{SCIENCE_LOGS}/fig4.log",
    localrule: True
    script:
        "../scripts/fig_flat_profiles.py"


rule fig5:
    input:
        com=lambda wc: _com(runout_cases()),
        rheology="results/calibration/rheology.json",
    params:
        provenance=lambda wc: provenance_of(runout_cases() + steady_cases()),
    output:
        figure=report("results/figures/fig5_flat_distance.png", caption="../report/fig5.rst", category="Figure 5"),
        csv="results/tables/fig5_runout.csv",
        md="results/tables/fig5_runout.md",
    conda:
        "../envs/longrunout.yaml"
    log:
        f"{SCIENCE_LOGS}/fig5.log",
    localrule: True
    script:
        "../scripts/fig_flat_distance.py"
