# Software of every rule, for `snakemake --use-conda` on machines without the
# project's .venv (the default here is the venv that `make venv` builds).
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
      - "pyyaml>=6.0"
