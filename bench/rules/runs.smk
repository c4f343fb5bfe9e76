# LAMMPS runs of the suite, through analysis.dem.simulate (the project's run path):
# one settled packing per (fidelity, packing), then every flow of a study that
# starts from it, in one job (common random numbers across fidelities).


wildcard_constraints:
    fidelity=r"[A-Za-z0-9_.-]+",
    packing=r"h[0-9.]+_w[0-9.]+_s[0-9]+",
    study=r"[a-z_]+",


rule settle:
    output:
        restart="raw/packings/{fidelity}/{packing}/settled.restart",
        record="raw/packings/{fidelity}/{packing}/settle.json",
    log:
        "raw/logs/packings/{fidelity}/{packing}/settle.log",
    conda:
        CONDA_ENV
    params:
        step="lrobench.runs:settle",
        kwargs=lambda wc: {"case": packing_case(wc)},
    script:
        STEP


rule run_group:
    input:
        packing="raw/packings/{fidelity}/{packing}/settled.restart",
    output:
        record="raw/runs/{study}/{fidelity}/{packing}.json",
    log:
        "raw/logs/runs/{study}/{fidelity}/{packing}.log",
    conda:
        CONDA_ENV
    params:
        step="lrobench.runs:run_group",
        kwargs=lambda wc: {"group": flow_group(wc)},
    script:
        STEP
