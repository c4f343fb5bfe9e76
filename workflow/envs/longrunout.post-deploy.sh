#!/usr/bin/env bash
# Run by snakemake inside the new conda env of workflow/envs/longrunout.yaml
# (`--use-conda`), from a copy under .snakemake/conda/, so it cannot find the
# project by its own path: workflow/rules/common.smk exports LONGRUNOUT_ROOT,
# the folder of the Snakefile.  Editable, so that the env runs the code of that
# checkout as it changes (the rules' code trigger then reruns what it affects).
set -euo pipefail
: "${LONGRUNOUT_ROOT:?not set: this script is run by snakemake --use-conda (workflow/rules/common.smk sets it)}"
python -m pip install --no-deps -e "$LONGRUNOUT_ROOT"
