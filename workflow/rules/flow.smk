# Flow of one case: the deck is rendered (and kept) next to its results, then
# run by LAMMPS from the shared settled packing.  LAMMPS works in
# results/<scene>/<case>/.lammps.run-partial/ (not an output: snakemake leaves it
# alone), which a run stopped by a signal keeps with its checkpoints; the next
# run_flow of the same deck resumes from them (analysis/dem/launch.py).

from analysis.dem.schedule import case_priority


rule render_flow:
    input:
        layer=lambda wc: f"{packing_dir(case_of(wc))}/layer.json",
        template=TEMPLATES / "in.flow.lmp",
        contact=TEMPLATES / "contact.lmp",
        # the partials in.flow.lmp includes: a change to the steady stop or the checkpoints re-renders
        partials=[TEMPLATES / "steady.lmp", TEMPLATES / "checkpoint.lmp"],
        code=RENDER_CODE,
    output:
        deck="results/{scene}/{case}/in.flow.lmp",
    log:
        "logs/{scene}/{case}/render_flow.log",
    priority: lambda wc: case_priority(case_of(wc))  # same order as its run
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=case_of,
        settings=lambda wc: settings_of(case_of(wc), "run"),
    script:
        "../scripts/render_flow.py"


rule run_flow:
    input:
        deck="results/{scene}/{case}/in.flow.lmp",
        restart=lambda wc: f"{packing_dir(case_of(wc))}/settled.restart",
    output:
        raw=directory("results/{scene}/{case}/lammps"),
    log:
        "logs/{scene}/{case}/run_flow.log",
    benchmark:
        "benchmarks/{scene}/{case}/run_flow.tsv"
    # Longest runs first (the expected CPU of each run, analysis.dem.schedule.case_priority), so that
    # no long run is left alone on one core at the end.  One rank per run: on 2 cores the set packs
    # to its CPU / 2 with one-rank jobs, and 2 ranks for the 96 d Figure 3 runs would end it later
    # (0.93 efficiency per rank; bench/results/schedule.md).
    priority: lambda wc: case_priority(case_of(wc))
    conda:
        "../envs/longrunout.yaml"
    threads: RANKS
    resources:
        tasks=RANKS,
        mpi="mpirun",
        runtime=lambda wc: runtime_minutes(case_of(wc), "flow", RANKS),
        mem_mb=2000,
    params:
        case=case_of,
        settings=lambda wc: settings_of(case_of(wc), "run"),
    script:
        "../scripts/run_flow.py"
