"""Interrupted LAMMPS runs resume from their checkpoints (tiny scenes, real snakemake and LAMMPS).

A snakemake run is started in its own process group and, once its LAMMPS run has
written a few checkpoints, that group (and only it) is killed with SIGKILL: snakemake,
the rule's Python and LAMMPS die at once, as on a node failure.  The rerun must resume
and give the result of the uninterrupted run.

Tolerance: none.  A resumed run re-reads positions, velocities and contact histories
from a restart file written between two chunks of the run, and the uninterrupted run
sets itself up again at that chunk boundary the same way (re-neighbouring, forces),
so the two are the same computation: measured bit-identical on 1 and 2 MPI ranks (COM
series, profiles, dumps, stop steps), for kills on the slope, on the flat plane and in
a steady run after its detector window had filled.  The tests therefore compare with
``assert_array_equal``; a LAMMPS or MPI change that broke this would show here first
(the flow is chaotic: a 1e-16 difference grows to ~1e-10 in a few hundred steps, and
the stage switches could then move by an output interval).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from analysis.dem.lammps_output import marker, read_ave_time, read_log
from analysis.post import h5io
from analysis.scenes import cases_from_config, validate_config

from snake_helpers import ROOT, SNAKEMAKE, TINY, run_snakemake

pytestmark = [pytest.mark.workflow, pytest.mark.lammps]

DEC = "results/deceleration/h12"
STEADY = "results/steady/h12"
SCRATCH = ".lammps.run-partial"
OUTPUTS = {DEC: ["com.h5", "profiles.h5", "profiles_dump.h5"], STEADY: ["com.h5", "profiles.h5"]}


def _targets(*cases: str) -> list[str]:
    return [f"{case}/{name}" for case in cases for name in OUTPUTS[case]]


def _config() -> dict:
    """The tiny slope+flat scene with a longer slope, and one tiny steady case, both checkpointing."""
    config = yaml.safe_load(TINY.read_text())
    dec = config["scenes"]["deceleration"]
    dec.update(H_com=[1.5], checkpoint_every_s=0.2)  # 3.1 s on the slope, 1 s on the flat: 20 checkpoints
    steady = config["scenes"]["steady"]
    steady.update(theta=[21], checkpoint_every_s=0.8)  # one checkpoint per detector block (0.83 s)
    config["scenes"] = {"deceleration": dec, "steady": steady}
    return config


def _write_config(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "resume.yaml"
    path.write_text(yaml.safe_dump(_config()))
    return path


def _checkpoints_written(log: Path) -> int:
    try:
        return log.read_text(errors="replace").count("LONGRUNOUT checkpoint step")
    except OSError:
        return 0


def _working_in(folder: Path) -> list[int]:
    """PIDs of the processes whose working directory is ``folder`` (read from /proc)."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and Path(os.readlink(entry / "cwd")) == folder.resolve():
                pids.append(int(entry.name))
        except OSError:
            continue
    return pids


def _kill_after_checkpoints(workdir: Path, config: Path, case: str, n: int, timeout: float = 300) -> None:
    """Start snakemake for ``case`` in a new process group; SIGKILL the group once the
    LAMMPS run of ``case`` has written ``n`` checkpoints."""
    cmd = [str(SNAKEMAKE), "-s", str(ROOT / "Snakefile"), "--directory", str(workdir), "--configfile",
           str(config), "-j1", f"{case}/com.h5"]
    with open(workdir / "killed_snakemake.log", "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
    log = workdir / case / SCRATCH / "log.lammps"
    deadline = time.monotonic() + timeout
    try:
        while _checkpoints_written(log) < n:
            assert proc.poll() is None, f"snakemake ended before {n} checkpoints: {(workdir / 'killed_snakemake.log').read_text()[-3000:]}"
            assert time.monotonic() < deadline, "no checkpoints in time"
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # this process group only
        proc.wait()
    assert not (workdir / case / "lammps").exists(), "the run finished before it was killed"
    time.sleep(0.2)
    assert _working_in(workdir / case / SCRATCH) == [], "a process of the killed run lives on"


def _rerun(workdir: Path, config: Path, case: str) -> None:
    run_snakemake(workdir, "--configfile", str(config), "--unlock")  # the killed snakemake's lock
    run_snakemake(workdir, "--configfile", str(config), "-j1", "--rerun-incomplete", *_targets(case))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """Both cases run in one go."""
    work = tmp_path_factory.mktemp("uninterrupted")
    config = _write_config(work)
    run_snakemake(work, "--configfile", str(config), "-j2", *_targets(DEC, STEADY))
    return work


@pytest.fixture(scope="module")
def killed_on_the_slope(tmp_path_factory) -> dict:
    """The slope+flat case killed after 5 checkpoints (t = 1 s of the 3.1 s slope), a copy of its
    scratch folder as the kill left it, then the rerun."""
    work = tmp_path_factory.mktemp("killed")
    config = _write_config(work)
    _kill_after_checkpoints(work, config, DEC, 5)
    left = tmp_path_factory.mktemp("left") / SCRATCH
    shutil.copytree(work / DEC / SCRATCH, left, symlinks=True)
    _rerun(work, config, DEC)
    return {"work": work, "left": left, "config": config}


def _series(folder: Path) -> dict:
    return read_ave_time(folder / "lammps" / "com.txt")


def _resumed_segment_first_step(log_text: str) -> int:
    """First thermo step after the 'LONGRUNOUT resumed' line."""
    after = log_text.split("LONGRUNOUT resumed", 1)[1].splitlines()
    for i, line in enumerate(after):
        if line.split()[:1] == ["Step"]:
            return int(after[i + 1].split()[0])
    raise AssertionError("no thermo output after the resume")


def test_killed_run_keeps_its_checkpoints(killed_on_the_slope):
    left = killed_on_the_slope["left"]
    assert json.loads((left / "resume.json").read_text())["deck_sha256"]
    states = sorted((left / "checkpoint").glob("*.state"))
    assert len(states) == 1 and (left / "checkpoint" / f"{states[0].stem}.restart").exists()
    text = states[0].read_text()
    for name in ("ckpt_step", "ckpt_time", "stage", "stage_start", "stage_end", "x_start"):
        assert f"variable        {name} equal " in text, name
    assert text.rstrip().endswith(f"# end of checkpoint {states[0].stem}")


def test_rerun_resumes_and_matches_the_uninterrupted_run(killed_on_the_slope, reference):
    work = killed_on_the_slope["work"]
    rule_log = (work / "logs/deceleration/h12/run_flow.log").read_text()
    assert "resumed from checkpoint at t = " in rule_log
    log_text = (work / DEC / "lammps/log.lammps").read_text()
    resumed = marker(read_log(work / DEC / "lammps/log.lammps"), "resumed")
    run = json.loads((work / DEC / "lammps/run.json").read_text())
    assert run["resumed_from"] == [[int(resumed["step"]), resumed["time"]]]
    # less simulated again than the whole run: the resumed LAMMPS run starts at the checkpoint
    first = _resumed_segment_first_step(log_text)
    last = int(marker(read_log(work / DEC / "lammps/log.lammps"), "flat_end")["step"])
    assert first == resumed["step"] and 0 < first < last
    # before the resume, the stage switch had not happened yet
    assert resumed["stage"] == 1 and log_text.index("LONGRUNOUT resumed") < log_text.index("LONGRUNOUT slope_end")
    # one log: steps counted once (the steps redone after the checkpoint were cut with the log)
    ref_run = json.loads((reference / DEC / "lammps/run.json").read_text())
    assert run["steps"] == ref_run["steps"] == last
    # continuous series: strictly increasing, every output step once, spacing com_every
    s = _series(work / DEC)
    steps = s["TimeStep"].astype(int)
    assert np.all(np.diff(s["t"]) > 0)
    every = int(steps[1] - steps[0])
    grid = steps[steps % every == 0]
    np.testing.assert_array_equal(grid, np.arange(0, grid[-1] + 1, every))
    # the same result as the uninterrupted run, to the last digit (see the module docstring)
    ref = _series(reference / DEC)
    for name in s:
        np.testing.assert_array_equal(s[name], ref[name], err_msg=name)
    a, attrs = h5io.read(work / DEC / "com.h5")
    b, ref_attrs = h5io.read(reference / DEC / "com.h5")
    assert abs(attrs["switch_time"] - ref_attrs["switch_time"]) <= 0.02  # within one output interval ...
    assert attrs["switch_step"] == ref_attrs["switch_step"]  # ... in fact at the same step
    assert json.loads(attrs["resumed_at_s"]) == [resumed["time"]] and json.loads(ref_attrs["resumed_at_s"]) == []
    for name in ("profiles.h5", "profiles_dump.h5"):
        p, _ = h5io.read(work / DEC / name)
        q, _ = h5io.read(reference / DEC / name)
        for key in p:
            np.testing.assert_array_equal(p[key], q[key], err_msg=f"{name}:{key}")
    for name in ("dump.lammpstrj", "overlap.dump", "profiles.txt"):
        assert (work / DEC / "lammps" / name).read_bytes() == (reference / DEC / "lammps" / name).read_bytes(), name
    # and nothing of the scratch folder is left
    assert not (work / DEC / SCRATCH).exists() and not (work / DEC / "lammps/checkpoint").exists()


def test_steady_run_resumes_with_its_detector_state(tmp_path, reference):
    """Killed after 12 detector blocks (its 10-block window full): the resumed run restores
    the block means and stops at the same block, with the same regression."""
    config = _write_config(tmp_path)
    _kill_after_checkpoints(tmp_path, config, STEADY, 12)
    _rerun(tmp_path, config, STEADY)
    info = read_log(tmp_path / STEADY / "lammps/log.lammps")
    resumed = marker(info, "resumed")
    block = int(next(m for m in info["markers"] if m.startswith("LONGRUNOUT checkpoint")).split()[3])
    assert resumed["step"] >= 12 * block  # one checkpoint per block: past the first full window of 10
    got, want = marker(info, "steady"), marker(read_log(reference / STEADY / "lammps/log.lammps"), "steady")
    assert got == want
    s, ref = _series(tmp_path / STEADY), _series(reference / STEADY)
    for name in s:
        np.testing.assert_array_equal(s[name], ref[name], err_msg=name)
    p, _ = h5io.read(tmp_path / STEADY / "profiles.h5")
    q, _ = h5io.read(reference / STEADY / "profiles.h5")
    for key in p:
        np.testing.assert_array_equal(p[key], q[key], err_msg=key)


def _case():
    return next(c for c in cases_from_config(validate_config(_config())) if c.scene == "deceleration")


def _run_flow_in(folder: Path, left: Path, reference: Path, deck_text: str | None = None):
    """run_flow of the slope+flat case with output folder/lammps, after putting ``left`` (a copy of
    a killed run's scratch folder) in place."""
    from analysis.dem.simulate import run_flow

    folder.mkdir(parents=True, exist_ok=True)
    shutil.copytree(left, folder / SCRATCH, symlinks=True)
    deck = folder / "in.flow.lmp"
    deck.write_text(deck_text if deck_text is not None else (reference / DEC / "in.flow.lmp").read_text())
    restart = reference / "results/packings/tiny/h12_w16_s1/settled.restart"
    return run_flow(_case(), deck, restart, folder / "lammps")


def test_checkpoint_of_another_deck_is_ignored_with_a_warning(tmp_path, killed_on_the_slope, reference, capsys):
    deck = (reference / DEC / "in.flow.lmp").read_text() + "# edited by hand\n"
    summary = _run_flow_in(tmp_path, killed_on_the_slope["left"], reference, deck)
    err = capsys.readouterr().err
    assert "WARNING" in err and "ignoring the interrupted run" in err and "another deck" in err
    assert "resumed from checkpoint" not in err and summary["resumed_from"] == []
    # started from the beginning: the same series as the uninterrupted run
    np.testing.assert_array_equal(_series(tmp_path)["x_com"], _series(reference / DEC)["x_com"])


@pytest.mark.parametrize("damage", ["restart cut short", "restart zeroed", "state cut short"])
def test_corrupt_checkpoint_is_ignored_with_a_warning(tmp_path, killed_on_the_slope, reference, capsys, damage):
    left = tmp_path / "left"
    shutil.copytree(killed_on_the_slope["left"], left, symlinks=True)
    (state,) = (left / "checkpoint").glob("*.state")
    restart = state.with_suffix(".restart")
    if damage == "restart cut short":
        os.truncate(restart, restart.stat().st_size // 2)
    elif damage == "restart zeroed":  # what a power loss can leave of a renamed, unflushed file
        restart.write_bytes(b"\0" * restart.stat().st_size)
    else:
        state.write_text("\n".join(state.read_text().splitlines()[:-2]) + "\n")
    summary = _run_flow_in(tmp_path / "run", left, reference)
    err = capsys.readouterr().err
    assert f"checkpoint at step {state.stem}" in err and "unusable" in err, err
    assert "no usable checkpoint" in err and "starting from the beginning" in err
    assert summary["resumed_from"] == []
    np.testing.assert_array_equal(_series(tmp_path / "run")["x_com"], _series(reference / DEC)["x_com"])


def test_sigterm_stops_lammps_and_keeps_the_checkpoints(tmp_path, reference):
    """SIGTERM to the rule's Python (what SLURM sends at the time limit, and snakemake when it
    stops): LAMMPS is stopped, the scratch folder kept, and the next run resumes."""
    folder = tmp_path / "case"
    folder.mkdir()
    deck = folder / "in.flow.lmp"
    deck.write_text((reference / DEC / "in.flow.lmp").read_text())
    restart = reference / "results/packings/tiny/h12_w16_s1/settled.restart"
    code = (f"import sys, yaml; sys.path.insert(0, {str(ROOT)!r}); sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
            "from test_resume import _case\nfrom analysis.dem.simulate import run_flow\n"
            f"run_flow(_case(), {str(deck)!r}, {str(restart)!r}, {str(folder / 'lammps')!r})\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    log = folder / SCRATCH / "log.lammps"
    deadline = time.monotonic() + 120
    while _checkpoints_written(log) < 3:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read() if proc.poll() else "timeout"
        time.sleep(0.005)
    proc.send_signal(signal.SIGTERM)  # the Python process only
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "stopped by SIGTERM" in out and "run the rule again to resume" in out, out
    # the launcher waited for LAMMPS itself (not for the wheel's lmp wrapper script, whose child would run on)
    assert _working_in(folder / SCRATCH) == [], "LAMMPS still running after its launcher was stopped"
    assert list((folder / SCRATCH / "checkpoint").glob("*.restart")) and not (folder / "lammps").exists()
    from analysis.dem.simulate import run_flow

    summary = run_flow(_case(), deck, restart, folder / "lammps")
    assert len(summary["resumed_from"]) == 1
    np.testing.assert_array_equal(_series(folder)["x_com"], _series(reference / DEC)["x_com"])


def test_settling_resumes_too(tmp_path, monkeypatch):
    """The settle deck checkpoints when its packing is expensive (forced here for a tiny one):
    killed after 5 checkpoints and run again, it resumes and settles to the same packing."""
    from analysis.dem import decks, simulate

    case = _case()
    monkeypatch.setattr(decks, "checkpoint_interval_s", lambda c, stage="flow": 0.2)
    runs = {}
    for name in ("uninterrupted", "killed"):
        folder = tmp_path / name
        folder.mkdir()
        simulate.write_initial_packing(case, folder / "initial.data", folder / "in.settle.lmp")
        assert "write_restart   checkpoint/next.restart" in (folder / "in.settle.lmp").read_text()
        args = [folder / n for n in ("in.settle.lmp", "initial.data", "settled.restart", "settled.dump", "layer.json")]
        code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
                "from test_resume import _case\nfrom analysis.dem.simulate import settle\n"
                f"settle(_case(), *{[str(a) for a in args]!r})\n")
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
        if name == "killed":
            log = folder / ".settled.restart.run-partial" / "log.lammps"
            deadline = time.monotonic() + 120
            while _checkpoints_written(log) < 5:
                assert proc.poll() is None and time.monotonic() < deadline, "settled before it was killed"
                time.sleep(0.002)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            assert not (folder / "settled.restart").exists()
            runs[name] = simulate.settle(case, *args)
        else:
            out, _ = proc.communicate(timeout=120)
            assert proc.returncode == 0, out
            runs[name] = json.loads((folder / "layer.json").read_text())
    assert len(runs["killed"]["resumed_from"]) == 1 and runs["uninterrupted"]["resumed_from"] == []
    assert (tmp_path / "killed/settled.dump").read_bytes() == (tmp_path / "uninterrupted/settled.dump").read_bytes()
    assert runs["killed"]["steps"] == runs["uninterrupted"]["steps"]
