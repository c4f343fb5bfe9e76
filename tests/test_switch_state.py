"""The exact state at the slope -> flat switch in every output, and dump image flags continuous
across the folds of checkpoints.

One tiny slope+flat case (the tiny deceleration scene) with a checkpoint every 0.5 s: each chunk
end folds the image flags into x_start (lammps_inputs/checkpoint.lmp, fold_images), so the run
has folds before and after the switch.  The workflow runs from a copy of the rule files and
decks (the package code is the repository's), so that the last test can edit a deck partial of
the copy and ask Snakemake what it would rerun.
"""
from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
import yaml
from scipy.interpolate import CubicHermiteSpline

from analysis.post import h5io
from snake_helpers import ROOT, SNAKEMAKE, TINY

pytestmark = [pytest.mark.workflow, pytest.mark.lammps]

CASE = "results/deceleration/h12"
TARGETS = [f"{CASE}/com.h5", f"{CASE}/profiles.h5", f"{CASE}/profiles_dump.h5",
           "results/figures/grains_deceleration_h12.png"]


def _snakemake(copy, config, *args, workdir=None):
    cmd = [str(SNAKEMAKE), "-s", str(copy / "Snakefile"), "--directory", str(workdir or copy), "--configfile",
           str(config), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    copy = tmp_path_factory.mktemp("switch")
    for name in ("workflow", "lammps_inputs", "config"):
        shutil.copytree(ROOT / name, copy / name)
    shutil.copy(ROOT / "Snakefile", copy / "Snakefile")
    (copy / "analysis").symlink_to(ROOT / "analysis")  # the rule files name its modules as code inputs
    tiny = yaml.safe_load(TINY.read_text())
    scene = tiny["scenes"]["deceleration"]
    scene["checkpoint_every_s"] = 0.5  # folds at 0.5, 1.0, 1.5 s on the slope and after the switch
    config = copy / "switch.yaml"
    config.write_text(yaml.safe_dump({"fidelities": {"tiny": tiny["fidelities"]["tiny"]},
                                      "scenes": {"deceleration": scene}}))
    _snakemake(copy, config, "-j1", *TARGETS)
    com, attrs = h5io.read(copy / CASE / "com.h5")
    return copy, config, com, attrs


def _frames(path):
    """(step, time [s], box width [m], {column: values}) of each frame of a text dump."""
    lines = path.read_text().split("\n")
    frames, i = [], 0
    while i < len(lines):
        if lines[i] == "ITEM: TIME":
            time, step, n = float(lines[i + 1]), int(lines[i + 3]), int(lines[i + 5])
            xlo, xhi = (float(v) for v in lines[i + 7].split()[:2])
            cols = lines[i + 10].split()[2:]
            data = np.array([[float(v) for v in row.split()] for row in lines[i + 11:i + 11 + n]])
            frames.append((step, time, xhi - xlo, dict(zip(cols, data.T))))
            i += 11 + n
        else:
            i += 1
    return frames


def test_switch_profile_is_the_profile_of_the_switch_step(run):
    copy, _, com, attrs = run
    data, pattrs = h5io.read(copy / CASE / "profiles.h5")
    sw = h5io.switch_profile(data)
    dt = float(attrs["dt"])
    assert int(pattrs["switch_step"]) == int(attrs["switch_step"])
    assert abs(sw["time"] - float(attrs["switch_time"])) < 0.5 * dt
    assert not np.any(np.isclose(data["time"], sw["time"], rtol=0, atol=0.5 * dt)), \
        "the switch step is not on the profile grid here: the test must see a profile of its own"
    assert sw["vx"].shape == data["y"].shape and np.max(sw["vx"]) > 0.5 * float(attrs["switch_v_com"])
    # the same profile from the dump's switch frame (MDAnalysis, analysis.post.dump_profiles), on the common bins
    dump, _ = h5io.read(copy / CASE / "profiles_dump.h5")
    (k,) = np.nonzero(np.abs(dump["time"] - sw["time"]) < 0.5 * dt)[0]
    _, i_situ, i_dump = np.intersect1d(np.round(data["y"], 9), np.round(dump["y"], 9), return_indices=True)
    assert i_situ.size >= data["y"].size - 2
    np.testing.assert_allclose(sw["vx"][i_situ], dump["vx"][k][i_dump], atol=1e-6)
    np.testing.assert_allclose(sw["count"][i_situ], dump["count"][k][i_dump])


def test_dump_holds_the_switch_frame_once_at_its_exact_time(run):
    copy, _, _, attrs = run
    frames = _frames(copy / CASE / "lammps" / "dump.lammpstrj")
    steps = [f[0] for f in frames]
    assert np.all(np.diff(steps) > 0), "a dump frame written twice or out of order"
    switch = [f for f in frames if f[0] == int(attrs["switch_step"])]
    assert len(switch) == 1
    assert switch[0][1] == pytest.approx(float(attrs["switch_time"]), rel=1e-10)
    every = np.diff(steps)
    assert len(set(every.tolist())) > 1, "the switch frame must lie off the dump interval here"


def test_unwrapped_x_is_continuous_across_folds(run):
    """x + ix L of each grain moves smoothly through the folds, and the grains' mean follows
    com.h5's x_com (LAMMPS's own running integral): ix is the whole count of box crossings."""
    copy, _, com, attrs = run
    log = (copy / CASE / "lammps" / "log.lammps").read_text()
    folds = [int(s) for s in re.findall(r"LONGRUNOUT checkpoint step (\d+)", log)]
    frames = _frames(copy / CASE / "lammps" / "dump.lammpstrj")
    assert len([s for s in folds if frames[0][0] < s < frames[-1][0]]) >= 3, folds
    width = frames[0][2]
    order = np.argsort(frames[0][3]["id"])
    xu = np.array([(f[3]["x"] + f[3]["ix"] * width)[np.argsort(f[3]["id"])] for f in frames])
    r = frames[0][3]["radius"][order]
    assert np.max(frames[-1][3]["ix"]) >= 1, "no grain crossed the box: the test sees no image flags"
    step_max = np.max(np.abs(np.diff(xu, axis=0)))
    assert step_max < 0.3 * width, f"a grain jumps {step_max:.3g} m between frames (box {width:.3g} m)"
    x_com = CubicHermiteSpline(com["time"], com["x_com"], com["v_com"])
    mean = (xu * r**2).sum(axis=1) / np.sum(r**2)
    times = np.array([f[1] for f in frames])
    tol = 0.2 * width / len(r)  # one grain one box width off shifts the mean by width / N
    np.testing.assert_allclose(mean - mean[0], x_com(times) - com["x_com"][0], atol=tol)


def test_grain_picture_shows_the_switch_step(run):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analysis.science.grain_pictures import grain_figure

    copy, _, _, attrs = run
    assert (copy / "results/figures/grains_deceleration_h12.png").stat().st_size > 10_000
    fig = grain_figure(copy / CASE / "lammps" / "dump.lammpstrj", float(attrs["dt"]),
                       {"switch": float(attrs["switch_time"]), "late": float(attrs["switch_time"]) + 0.33})
    first, second = (ax.get_title() for ax in fig.axes[:2])
    assert f"(step {int(attrs['switch_step'])})" in first and f"{float(attrs['switch_time']):.4f} s" in first
    assert "nearest" not in first and "nearest" in second
    plt.close(fig)


def test_the_switch_outputs_leave_the_run_unchanged(run, tmp_path):
    """The same case without profiles and dumps runs the same steps to the last digit: recording
    the state at the switch reads it and changes nothing (a run 0 there would, at round-off)."""
    copy, config, _, _ = run
    bare = yaml.safe_load(config.read_text())
    bare["scenes"]["deceleration"]["outputs"].update(profiles_every_s=None, dumps_every_s=None)
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(bare))
    _snakemake(copy, path, "-j1", f"{CASE}/lammps", workdir=tmp_path)
    assert (tmp_path / CASE / "lammps" / "com.txt").read_text() == (copy / CASE / "lammps" / "com.txt").read_text()
    assert not (tmp_path / CASE / "lammps" / "switch_profile.txt").exists()


@pytest.mark.parametrize("partial, settle", [("steady.lmp", False), ("checkpoint.lmp", True)])
def test_an_edited_deck_partial_reruns_the_flow(run, partial, settle):
    copy, config, _, _ = run
    assert "Nothing to be done" in _snakemake(copy, config, "-n", *TARGETS)
    path = copy / "lammps_inputs" / partial
    original = path.read_text()
    try:
        path.write_text(original + "{# edited #}\n")
        out = _snakemake(copy, config, "-n", *TARGETS)
    finally:
        path.write_text(original)
    jobs = set(re.findall(r"^(?:local)?rule (\w+):$", out, flags=re.M))
    assert {"render_flow", "run_flow", "com_series", "depth_profiles", "grain_picture"} <= jobs, jobs
    assert ("settle" in jobs) == settle  # in.settle.lmp imports checkpoint.lmp, not steady.lmp
