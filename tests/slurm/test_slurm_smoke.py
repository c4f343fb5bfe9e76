"""Smoke test: Snakemake's SLURM executor on a real one-node SLURM cluster.

1. installs Debian's SLURM + munge if missing (timed),
2. starts munged/slurmctld/slurmd on localhost in a temp folder (timed),
3. runs a tiny workflow with ``snakemake --executor slurm`` through a profile:
   LAMMPS on 2 MPI ranks launched by ``mpirun`` and by ``srun --mpi=pmi2``
   inside the allocation, a plain (non-MPI) remote rule, and local rules,
4. reports the timings in the terminal summary ("slurm smoke timings").

Needs root (the daemons run as SlurmUser=root) and apt-get if SLURM is not
installed yet; it is skipped, with the reason, only when those are missing or
when LONGRUNOUT_SKIP_SLURM=1 is set.  See FINDINGS.md.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

import cluster as slurm_cluster  # tests/slurm/cluster.py (path set in conftest)

pytestmark = pytest.mark.slurm

HERE = Path(__file__).parent
VENV_BIN = Path(sys.executable).parent
SNAKEMAKE = VENV_BIN / "snakemake"


def test_cluster_is_up(cluster, slurm_timings):
    out = cluster.run("sinfo", "-h", "-o", "%P %a %D %t %N").stdout.split()
    assert out[:4] == [f"{cluster.partition}*", "up", "1", "idle"], out
    assert cluster.run("srun", "-n2", "hostname").stdout.split() == [cluster.node] * 2
    # raw sbatch round trip: submit -> COMPLETED as seen by squeue
    t0 = time.monotonic()
    jobid = cluster.run("sbatch", "--parsable", "-n1", "--wrap", "true").stdout.strip()
    deadline = t0 + 60
    state = ""
    while time.monotonic() < deadline:
        state = cluster.run("squeue", "-h", "--states=all", "-j", jobid, "-o",
                            "%T").stdout.strip()
        if state in ("COMPLETED", "FAILED", "CANCELLED"):
            break
        time.sleep(0.1)
    assert state == "COMPLETED"
    slurm_timings["sbatch round trip"] = time.monotonic() - t0


LAUNCHERS = {"mpirun": "mpirun", "srun": "srun --mpi=pmi2 --kill-on-bad-exit=1"}

SNAKEFILE = '''\
localrules: all, write_input, summarize

rule all:
    input: "summary.txt"

rule write_input:          # local rule
    output: "in.test"
    shell: "cp in.template {output}"

rule lammps_mpirun:        # MPICH's hydra mpirun inside the allocation
    input: "in.test"
    output: "mpirun/log.lammps"
    resources: tasks=2, mpi="mpirun", mem_mb=1000, runtime=10
    shell: "env | grep ^SLURM_ | sort > mpirun/slurm_env.txt; "
           "{resources.mpi} -n {resources.tasks} lmp -in {input} -log {output} -nocite"

rule lammps_srun:          # srun + Slurm's PMI2 plugin talking to MPICH
    # ~4% of launches die in MPI_Init ("Message truncated", see FINDINGS.md);
    # --kill-on-bad-exit ends the step at once instead of leaving the other
    # rank spinning until the time limit, and the profile's retries resubmit.
    input: "in.test"
    output: "srun/log.lammps"
    resources: tasks=2, mpi="srun --mpi=pmi2 --kill-on-bad-exit=1", mem_mb=1000, runtime=10
    shell: "{resources.mpi} -n {resources.tasks} lmp -in {input} -log {output} -nocite"

rule where:                # plain remote rule: jobstep wraps it in `srun -n1`
    output: "where.txt"
    resources: mem_mb=100, runtime=5
    shell: "echo job=$SLURM_JOB_ID host=$(hostname) > {output}"

rule summarize:            # local rule
    input: "mpirun/log.lammps", "srun/log.lammps", "where.txt"
    output: "summary.txt"
    shell: "grep -H -E 'MPI processor grid|MPI tasks' {input[0]} {input[1]} > {output}; cat {input[2]} >> {output}"
'''

PROFILE = """\
executor: slurm
jobs: 4
latency-wait: 10
printshellcmds: true
retries: 2
# the plugin defaults to sacct whenever the binary exists; with
# AccountingStorageType=accounting_storage/none sacct answers
# "Slurm accounting storage is disabled", so ask squeue instead
# (needs MinJobAge >= 3 * init-seconds-before-status-checks).
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 2
slurm-keep-successful-logs: true
default-resources:
  slurm_partition: "{partition}"
  mem_mb: 500
  runtime: 10
"""


def _write_workflow(root: Path, partition: str) -> Path:
    (root / "profile").mkdir(parents=True)
    (root / "Snakefile").write_text(SNAKEFILE)
    (root / "in.template").write_text((HERE / "in.granular2d").read_text())
    (root / "profile" / "config.yaml").write_text(PROFILE.format(partition=partition))
    return root


def _slurm_logs(root: Path, n=60) -> str:
    out = []
    for f in sorted((root / ".snakemake" / "slurm_logs").rglob("*.log")):
        out.append(f"==> {f} <==\n" + "\n".join(f.read_text().splitlines()[-n:]))
    return "\n".join(out)


def test_snakemake_slurm_executor_mpi(cluster, tmp_path, slurm_timings):
    pytest.importorskip(
        "snakemake_executor_plugin_slurm",
        reason="snakemake-executor-plugin-slurm not installed (pip install -e '.[slurm]')",
    )
    assert SNAKEMAKE.exists(), SNAKEMAKE
    assert cluster.hostname_resolves, (
        f"hostname {cluster.node!r} does not resolve to loopback: MPICH's mpirun "
        "would fail to connect back; add it to /etc/hosts")
    root = _write_workflow(tmp_path / "wf", cluster.partition)
    env = dict(cluster.env, PATH=f"{VENV_BIN}{os.pathsep}{cluster.env['PATH']}")
    t0 = time.monotonic()
    try:
        p = subprocess.run(
            [str(SNAKEMAKE), "--profile", str(root / "profile"), "--directory",
             str(root), "--snakefile", str(root / "Snakefile")],
            cwd=root, env=env, capture_output=True, text=True, timeout=600,
        )
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"snakemake timed out\n{e.stdout}\n{e.stderr}\n{_slurm_logs(root)}"
                    f"\n{cluster.log_tail()}")
    wall = time.monotonic() - t0
    report = (f"snakemake rc={p.returncode}\n--- stdout\n{p.stdout[-4000:]}\n"
              f"--- stderr\n{p.stderr[-8000:]}\n{_slurm_logs(root)}\n"
              f"{cluster.log_tail(80)}")
    assert p.returncode == 0, report

    # every remote rule really went through sbatch (jobs named by the run uuid)
    jobs = cluster.run("squeue", "-h", "--states=all", "-o", "%i|%j|%T|%k").stdout
    rows = sorted((int(r[0]), r[3], r[2]) for r in (x.split("|") for x in jobs.split())
                  if r[3].startswith("rule_"))
    final = {rule: state for _, rule, state in rows}  # last attempt wins
    assert final == {
        "rule_lammps_mpirun": "COMPLETED",
        "rule_lammps_srun": "COMPLETED",
        "rule_where": "COMPLETED",
    }, (jobs, report)
    failed = [f"{rule}={state}" for _, rule, state in rows if state != "COMPLETED"]

    for launcher in LAUNCHERS:
        log = (root / launcher / "log.lammps").read_text()
        assert "2 by 1 by 1 MPI processor grid" in log, (launcher, log[-2000:])
        assert re.search(r"with 2 MPI tasks x 1 OpenMP threads", log), launcher
        assert re.search(r"on 2 procs for 1000 steps with 100 atoms", log), launcher
    # the jobstep plugin strips SLURM_* (bar the job id) before running an
    # MPI rule's shell, so hydra's mpirun does not see the allocation
    slurm_env = (root / "mpirun" / "slurm_env.txt").read_text()
    assert "SLURM_JOB_ID=" in slurm_env, slurm_env
    where = (root / "where.txt").read_text()
    assert re.match(rf"job=\d+ host={cluster.node}$", where.strip()), where
    summary = (root / "summary.txt").read_text()
    assert summary.count("2 by 1 by 1 MPI processor grid") == 2, summary

    slurm_timings["snakemake run (3 rules)"] = wall
    slurm_timings["  slurm jobs submitted"] = f"{len(rows)}" + (
        f" (retried after: {', '.join(failed)})" if failed else "")
    slurm_timings["  per slurm job (mean)"] = wall / len(rows)
