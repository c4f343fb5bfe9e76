# Settled packings: made once per (fidelity, h, width, seed), shared by every
# angle and drop height that needs them.  Settling works in
# .settled.restart.run-partial/ next to the outputs and, for expensive packings,
# checkpoints there: an interrupted settle resumes (analysis/dem/launch.py).


rule initial_packing:
    input:
        template=TEMPLATES / "in.settle.lmp",
        contact=TEMPLATES / "contact.lmp",
        partials=TEMPLATES / "checkpoint.lmp",  # imported by in.settle.lmp
        code=RENDER_CODE,
    output:
        data="results/packings/{fidelity}/{packing}/initial.data",
        deck="results/packings/{fidelity}/{packing}/in.settle.lmp",
    log:
        "logs/packings/{fidelity}/{packing}/initial_packing.log",
    priority: 1000000
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=packing_of,
        settings=lambda wc: settings_of(packing_of(wc), "packing"),
    script:
        "../scripts/initial_packing.py"


rule settle:
    input:
        data="results/packings/{fidelity}/{packing}/initial.data",
        deck="results/packings/{fidelity}/{packing}/in.settle.lmp",
    output:
        restart="results/packings/{fidelity}/{packing}/settled.restart",
        dump="results/packings/{fidelity}/{packing}/settled.dump",
        layer="results/packings/{fidelity}/{packing}/layer.json",
    log:
        "logs/packings/{fidelity}/{packing}/settle.log",
    benchmark:
        "benchmarks/packings/{fidelity}/{packing}/settle.tsv"
    priority: 1000000  # a packing unlocks every case that shares it
    conda:
        "../envs/longrunout.yaml"
    threads: RANKS
    resources:
        tasks=RANKS,
        mpi="mpirun",
        runtime=lambda wc: runtime_minutes(packing_of(wc), "settle", RANKS),
        mem_mb=2000,
    params:
        case=packing_of,
        settings=lambda wc: settings_of(packing_of(wc), "packing"),
    script:
        "../scripts/settle.py"
