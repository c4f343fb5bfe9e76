# Finite slides (issue 19 item 2, docs/slide.md): a layer covering a glued slope released into a
# flat valley, run until at rest, its deposit measured, the scene's volumes, angles and seeds
# summarised against the 2-D Eqs. 22-24.  The cases come from the config key `slide`
# (analysis.scenes.SlideCase):
#   snakemake -j1 slide --configfile config/slide.yaml
# Each case works in results/slide/<scene>/<case>/; LAMMPS in a scratch folder next to lammps/.
from analysis.dem.job_request import runtime_minutes as deck_runtime_minutes
from analysis.dem.slide import check_numerics as check_slide_numerics
from analysis.scenes import slide_case_of, slide_cases_from_config

SLIDES = {(c.scene, c.name): c for c in slide_cases_from_config(config)}
# the stability map at the layer thickness (refused unless allow_unstable: true)
check_slide_numerics(config, list(SLIDES.values()))
SLIDE_CODE = [
    Path(workflow.basedir) / "analysis" / "dem" / name
    for name in ("slide.py", "collapse.py", "decks.py", "contact.py", "packing.py")
]
SLIDE_DEPOSITS = [f"results/slide/{s}/{n}/deposit.h5" for s, n in SLIDES]
SLIDE_TARGETS = (
    [
        f"results/slide_summary/{name}"
        for name in (
            "summary.csv",
            "summary.md",
            "cases.csv",
            "slide.png",
            "deposits.png",
            "series.png",
            "paper_rows.md",
            "paper_rows.csv",
            "fits.json",
            "fidelity.csv",
            "fidelity.md",
        )
    ]
    if SLIDES
    else []
)


rule slide:
    input:
        SLIDE_TARGETS,


rule slide_initial:
    input:
        template=TEMPLATES / "in.slide.lmp",
        contact=TEMPLATES / "contact.lmp",
        code=SLIDE_CODE,
    output:
        data="results/slide/{sscene}/{scase}/initial.data",
        deck="results/slide/{sscene}/{scase}/in.slide.lmp",
    log:
        "logs/slide/{sscene}/{scase}/slide_initial.log",
    wildcard_constraints:
        scase=r"H[0-9.]+_t[0-9.]+_s[0-9]+",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase),
        settings=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase).settings("run"),
    script:
        "../scripts/slide_initial.py"


rule slide_run:
    input:
        deck="results/slide/{sscene}/{scase}/in.slide.lmp",
        data="results/slide/{sscene}/{scase}/initial.data",
    output:
        raw=directory("results/slide/{sscene}/{scase}/lammps"),
    log:
        "logs/slide/{sscene}/{scase}/slide_run.log",
    benchmark:
        "benchmarks/slide/{sscene}/{scase}/slide_run.tsv"
    wildcard_constraints:
        scase=r"H[0-9.]+_t[0-9.]+_s[0-9]+",
    # smallest volumes first: a sweep cut short keeps the cheapest complete points
    priority: lambda wc: -int(slide_case_of(SLIDES, wc.sscene, wc.scase).area_nominal_d2)
    conda:
        "../envs/longrunout.yaml"
    threads: RANKS
    resources:
        tasks=RANKS,
        mpi="mpirun",
        # the deck's whole budget (no checkpoints: a job stopped at its limit starts over)
        runtime=lambda wc: deck_runtime_minutes(slide_case_of(SLIDES, wc.sscene, wc.scase), RANKS),
        mem_mb=2000,
    params:
        case=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase),
        settings=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase).settings("run"),
    script:
        "../scripts/slide_run.py"


rule slide_deposit:
    input:
        raw="results/slide/{sscene}/{scase}/lammps",
        code=[
            Path(workflow.basedir) / "analysis" / "post" / "slide.py",
            Path(workflow.basedir) / "analysis" / "dem" / "slide_cost.py",
        ],
    output:
        "results/slide/{sscene}/{scase}/deposit.h5",
    log:
        "logs/slide/{sscene}/{scase}/slide_deposit.log",
    wildcard_constraints:
        scase=r"H[0-9.]+_t[0-9.]+_s[0-9]+",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase),
        settings=lambda wc: slide_case_of(SLIDES, wc.sscene, wc.scase).settings("all"),
    script:
        "../scripts/slide_deposit.py"


rule slide_summary:
    input:
        deposits=SLIDE_DEPOSITS,
        rheology=Path(workflow.basedir) / "docs" / "default_run" / "rheology.json",
        full_sweep=Path(workflow.basedir) / "docs" / "slide" / "full_sweep_cost.json",
        code=[
            Path(workflow.basedir) / "analysis" / "science" / name
            for name in (
                "slide.py",
                "slide_trends.py",
                "slide_figures.py",
                "slide_fidelity.py",
                "fidelity.py",
            )
        ],
    output:
        summary="results/slide_summary/summary.csv",
        md="results/slide_summary/summary.md",
        cases="results/slide_summary/cases.csv",
        figure="results/slide_summary/slide.png",
        pictures="results/slide_summary/deposits.png",
        series="results/slide_summary/series.png",
        paper_rows="results/slide_summary/paper_rows.md",
        paper_rows_csv="results/slide_summary/paper_rows.csv",
        fits="results/slide_summary/fits.json",
        # the slides run at two time steps, paired by seed (a header and "no pairs" without them)
        fidelity_csv="results/slide_summary/fidelity.csv",
        fidelity_md="results/slide_summary/fidelity.md",
    log:
        "logs/slide/slide_summary.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    script:
        "../scripts/slide_summary.py"


# Heim's ratio of the slides beside the field avalanches of Figures 6-7, on the dimensionless axes
# of Eq. 24 (H/L against l/H; docs/slide.md): from the tracked slide tables, no LAMMPS.
#   snakemake -j1 slide_field --configfile config/slide.yaml
rule slide_field:
    input:
        table=FIELD_TABLE,
        summary=Path(workflow.basedir) / "docs" / "slide" / "summary.csv",
        cases=Path(workflow.basedir) / "docs" / "slide" / "cases.csv",
        fits=Path(workflow.basedir) / "docs" / "slide" / "fits.json",
        code=[Path(workflow.basedir) / "analysis" / "science" / name for name in ("field.py", "slide_field.py")],
    output:
        figure="docs/slide/heim_vs_spread.png",
        points="docs/slide/heim_vs_spread.csv",
        numbers="docs/slide/heim_vs_spread.json",
        caption="docs/slide/heim_vs_spread.md",
    log:
        "logs/slide/slide_field.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        # the paper's values of Figures 6-7 (analysis/science/field.py)
        mu0=FIELD_MU0,
        alpha_thr=FIELD_ALPHA_THR,
    script:
        "../scripts/slide_field.py"
