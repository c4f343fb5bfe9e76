# Added after suite.yaml (`--configfile config/suite.yaml config/one_process.yaml`):
# the suite without the two studies that run two LAMMPS processes at once (they
# need both cores of an otherwise idle 2-core machine).
bench:
  skip: [ranks, default_run]
