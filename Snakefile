# longrunout: DEM (LAMMPS) experiments of Parez & Aharonov (2015) and their theory.
#   snakemake -j2                                      every configured case
#   snakemake -j2 results/acceleration/h48_s1/com.h5   one case (h = 48 d, seed 1)
#   snakemake -j2 --configfile config/tiny.yaml        the tiny CI scene
from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")


# The default config, found next to this Snakefile whatever the working
# directory; a --configfile on the command line replaces it (not merged).
if not workflow.overwrite_configfiles:

    configfile: str(Path(workflow.basedir) / "config" / "config.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/flow.smk"
include: "workflow/rules/postprocess.smk"
include: "workflow/rules/field.smk"
include: "workflow/rules/science.smk"
include: "workflow/rules/animation.smk"
include: "workflow/rules/spreading.smk"
include: "workflow/rules/shear.smk"
include: "workflow/rules/slide.smk"
include: "workflow/rules/threshold.smk"
include: "workflow/rules/width.smk"


rule all:
    default_target: True
    input:
        all_case_outputs(),
        FIELD_TARGETS,
        science_outputs(),
        WIDTH_TARGETS,
