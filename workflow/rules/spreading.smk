# Column collapse (issue 19, docs/spreading.md): a column released on the glued base, run until
# at rest, its deposit measured, the scene's seeds and aspect ratios compared with the published
# 2-D scalings.  The cases come from the config key `collapse` (analysis.scenes.CollapseCase):
#   snakemake -j2 spreading --configfile config/collapse.yaml
# Each case works in results/collapse/<scene>/<case>/; LAMMPS in a scratch folder next to lammps/.
from analysis.dem.collapse import check_numerics as check_collapse_numerics
from analysis.dem.job_request import runtime_minutes as deck_runtime_minutes
from analysis.scenes import collapse_cases_from_config

COLLAPSES = {(c.scene, c.name): c for c in collapse_cases_from_config(config)}
# the stability map at the column height (refused unless allow_unstable: true)
check_collapse_numerics(config, list(COLLAPSES.values()))
COLLAPSE_CODE = [
    Path(workflow.basedir) / "analysis" / "dem" / name
    for name in ("collapse.py", "decks.py", "contact.py", "packing.py")
]


COLLAPSE_DEPOSITS = [f"results/collapse/{s}/{n}/deposit.h5" for s, n in COLLAPSES]
SPREADING_TARGETS = (
    [
        f"results/spreading/{name}"
        for name in (
            "summary.csv",
            "summary.md",
            "cases.csv",
            "spreading.png",
            "deposits.png",
            "fidelity.csv",
            "fidelity.md",
        )
    ]
    if COLLAPSES
    else []
)


rule spreading:
    input:
        SPREADING_TARGETS,


rule collapse_initial:
    input:
        template=TEMPLATES / "in.collapse.lmp",
        contact=TEMPLATES / "contact.lmp",
        code=COLLAPSE_CODE,
    output:
        data="results/collapse/{cscene}/{ccase}/initial.data",
        deck="results/collapse/{cscene}/{ccase}/in.collapse.lmp",
    log:
        "logs/collapse/{cscene}/{ccase}/collapse_initial.log",
    wildcard_constraints:
        ccase=r"L[0-9.]+_a[0-9.]+_s[0-9]+",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=collapse_of,
        settings=lambda wc: collapse_of(wc).settings("run"),
    script:
        "../scripts/collapse_initial.py"


rule collapse_run:
    input:
        deck="results/collapse/{cscene}/{ccase}/in.collapse.lmp",
        data="results/collapse/{cscene}/{ccase}/initial.data",
    output:
        raw=directory("results/collapse/{cscene}/{ccase}/lammps"),
    log:
        "logs/collapse/{cscene}/{ccase}/collapse_run.log",
    benchmark:
        "benchmarks/collapse/{cscene}/{ccase}/collapse_run.tsv"
    wildcard_constraints:
        ccase=r"L[0-9.]+_a[0-9.]+_s[0-9]+",
    # tallest columns first (the cost grows with the grains and the collapse time)
    priority: lambda wc: int(collapse_of(wc).aspect ** 1.5 * collapse_of(wc).L_i_d ** 2)
    conda:
        "../envs/longrunout.yaml"
    threads: RANKS
    resources:
        tasks=RANKS,
        mpi="mpirun",
        # the deck's whole budget (no checkpoints: a job stopped at its limit starts over)
        runtime=lambda wc: deck_runtime_minutes(collapse_of(wc), RANKS),
        mem_mb=2000,
    params:
        case=collapse_of,
        settings=lambda wc: collapse_of(wc).settings("run"),
    script:
        "../scripts/collapse_run.py"


rule collapse_deposit:
    input:
        raw="results/collapse/{cscene}/{ccase}/lammps",
        code=Path(workflow.basedir) / "analysis" / "post" / "deposit.py",
    output:
        "results/collapse/{cscene}/{ccase}/deposit.h5",
    log:
        "logs/collapse/{cscene}/{ccase}/collapse_deposit.log",
    wildcard_constraints:
        ccase=r"L[0-9.]+_a[0-9.]+_s[0-9]+",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=collapse_of,
        settings=lambda wc: collapse_of(wc).settings("all"),
    script:
        "../scripts/collapse_deposit.py"


rule collapse_summary:
    input:
        deposits=COLLAPSE_DEPOSITS,
        code=[Path(workflow.basedir) / "analysis" / "science" / name for name in ("spreading.py", "fidelity.py")],
    output:
        summary="results/spreading/summary.csv",
        md="results/spreading/summary.md",
        cases="results/spreading/cases.csv",
        figure="results/spreading/spreading.png",
        pictures="results/spreading/deposits.png",
        # the columns run at two time steps, paired by seed (a header and "no pairs" without them)
        fidelity_csv="results/spreading/fidelity.csv",
        fidelity_md="results/spreading/fidelity.md",
    log:
        "logs/spreading/collapse_summary.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    script:
        "../scripts/collapse_summary.py"
