# A GIF of the layer on the slope and on the flat plane (analysis/science/animation.py), from the
# per-atom dump of the Figure 4 case (first seed, when its scene writes dumps: grain_picture_cases
# and animation_path in common.smk).


rule animation:
    input:
        raw="results/{scene}/{case}/lammps",
        com="results/{scene}/{case}/com.h5",
    output:
        gif=report(
            "results/figures/animation_{scene}_{case}.gif",
            caption="../report/animation.rst",
            category="Grains",
        ),
    log:
        "logs/science/animation_{scene}_{case}.log",
    localrule: True
    conda:
        "../envs/longrunout.yaml"
    params:
        # at most 60 frames of the dump at 4 frames per second, under 3 MB (lower dpi until it fits)
        max_frames=60,
        fps=4,
        max_bytes=3_000_000,
    script:
        "../scripts/animation.py"
