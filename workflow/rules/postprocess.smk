# Raw LAMMPS output -> self-describing HDF5 (com.h5, profiles.h5, profiles_dump.h5).


rule com_series:
    input:
        raw="results/{scene}/{case}/lammps",
        layer=lambda wc: f"{packing_dir(case_of(wc))}/layer.json",
    output:
        "results/{scene}/{case}/com.h5",
    log:
        "logs/{scene}/{case}/com_series.log",
    benchmark:
        "benchmarks/{scene}/{case}/com_series.tsv"
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=case_of,
        settings=lambda wc: settings_of(case_of(wc), "all"),
    script:
        "../scripts/com_series.py"


rule depth_profiles:
    input:
        raw="results/{scene}/{case}/lammps",
        layer=lambda wc: f"{packing_dir(case_of(wc))}/layer.json",
    output:
        "results/{scene}/{case}/profiles.h5",
    log:
        "logs/{scene}/{case}/depth_profiles.log",
    benchmark:
        "benchmarks/{scene}/{case}/depth_profiles.tsv"
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=case_of,
        settings=lambda wc: settings_of(case_of(wc), "all"),
    script:
        "../scripts/depth_profiles.py"


rule dump_profiles:
    input:
        raw="results/{scene}/{case}/lammps",
        layer=lambda wc: f"{packing_dir(case_of(wc))}/layer.json",
    output:
        "results/{scene}/{case}/profiles_dump.h5",
    log:
        "logs/{scene}/{case}/dump_profiles.log",
    benchmark:
        "benchmarks/{scene}/{case}/dump_profiles.tsv"
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        case=case_of,
        settings=lambda wc: settings_of(case_of(wc), "all"),
    script:
        "../scripts/dump_profiles.py"
