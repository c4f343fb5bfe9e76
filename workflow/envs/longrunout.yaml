# Software of every rule, for `snakemake --use-conda` (the default is the .venv
# that `make venv` builds).  The project's dependencies (pyproject.toml, without
# snakemake: a job imports the snakemake that runs the workflow); the project
# itself is installed into the env, editable, by longrunout.post-deploy.sh.
# Keep this list equal to pyproject.toml's (tests/test_config_errors.py checks it).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - "lammps[mpi]>=2025.7.22"
      - "numpy>=2.0"
      - "scipy>=1.13"
      - "MDAnalysis>=2.8"
      - "h5py>=3.11"
      - "matplotlib>=3.9"
      - "jinja2>=3.1"
      - "jsonschema>=4.20"
      - "pyyaml>=6.0"
