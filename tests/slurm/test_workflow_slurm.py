"""The project's own workflow on a real one-node SLURM cluster.

`snakemake --profile profiles/slurm` runs one tiny case (settle + flow: two
SLURM jobs with 2 MPI ranks each; rendering and post-processing stay local)
and its results must equal those of the local run of the same case with the
same seed and the same number of ranks.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.post import h5io
from analysis.dem.lammps_output import read_log

pytestmark = pytest.mark.slurm

ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
TARGET = "results/deceleration/h12/com.h5"
ARGS = ["-s", str(ROOT / "Snakefile"), "--configfile", str(ROOT / "config" / "tiny.yaml"),
        "--config", "ranks=2"]


def _snakemake(workdir: Path, *extra: str, env=None) -> subprocess.CompletedProcess:
    cmd = [str(VENV_BIN / "snakemake"), *ARGS, "--directory", str(workdir), *extra, TARGET]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-5000:]}\n{proc.stderr[-5000:]}"
    return proc


def test_tiny_case_on_slurm_equals_local_run(cluster, tmp_path, slurm_timings):
    import time

    local, remote = tmp_path / "local", tmp_path / "slurm"
    _snakemake(local, "-j2")
    env = dict(cluster.env, PATH=f"{VENV_BIN}{os.pathsep}{cluster.env['PATH']}")
    t0 = time.monotonic()
    proc = _snakemake(remote, "--profile", str(ROOT / "profiles" / "slurm"), env=env)
    slurm_timings["tiny case via profiles/slurm"] = time.monotonic() - t0

    # the LAMMPS rules went through the queue, the light rules did not
    jobs = cluster.run("squeue", "-h", "--states=all", "-o", "%j|%T").stdout
    text = proc.stdout + proc.stderr
    assert "settle" in text and "run_flow" in text
    assert jobs.count("COMPLETED") >= 2, jobs

    # LAMMPS ran on 2 MPI ranks inside SLURM
    log = remote / "results/deceleration/h12/lammps/log.lammps"
    info = read_log(log)
    assert info["ranks"] == 2 and np.prod(info["grid"]) == 2, info
    assert "2 MPI tasks" in log.read_text() or "with 2 MPI tasks" in log.read_text()

    # same seed, same ranks: the same numbers
    a, attrs_a = h5io.read(local / TARGET)
    b, attrs_b = h5io.read(remote / TARGET)
    assert attrs_a["ranks"] == attrs_b["ranks"] == 2
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert attrs_a["deck_sha256"] == attrs_b["deck_sha256"]
