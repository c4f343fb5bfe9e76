"""x_com stays the integral of v_com beyond 512 box widths (LAMMPS image flags wrap there).

A narrow layer on a steep slope runs ~600 box widths in seconds of CPU (violent collisions:
the overlap limit is raised, the test is about distance).  Chunked (here by
checkpoints), the deck folds image flags into x_start after every chunk and x_com is
right; unchunked, the flags wrap and the run must fail instead of publishing a wrong
distance (analysis.dem.simulate.check_distance).
"""
import numpy as np
import pytest
import yaml

from analysis.dem.launch import LammpsRunError
from analysis.dem.simulate import IMAGE_WRAP, check_distance
from analysis.post import h5io
from snake_helpers import run_snakemake

FAST_LAYER = {
    "fidelities": {"tiny": {"E": 1.31e9, "dt_factor": 10, "max_overlap_d": 0.3}},
    "scenes": {"steep": {"fidelity": "tiny", "stages": "slope", "slope_stop": "duration", "duration_s": 18,
                         "h_d": [6], "theta": [50], "width_d": [8], "outputs": {"com_every_s": 0.05}}},
}


def smooth_series(n=400, dt=0.05, a=4.0):
    t = np.arange(n) * dt
    return {"t": t, "x_com": 0.5 * a * t**2, "v_com": a * t}


def test_smooth_motion_passes_and_a_wrap_is_caught():
    s = smooth_series()
    check_distance(s, width=0.8, n_atoms=60, label="case x")
    quantum = IMAGE_WRAP * 0.8 / 60
    s["x_com"][200:] -= quantum  # one grain's image flag wrapping from +511 to -512
    with pytest.raises(LammpsRunError, match="image flags wrapped"):
        check_distance(s, width=0.8, n_atoms=60, label="case x")


@pytest.mark.workflow
@pytest.mark.lammps
def test_folded_images_keep_x_com_past_512_box_widths(tmp_path):
    chunked = yaml.safe_load(yaml.safe_dump(FAST_LAYER))
    chunked["scenes"]["steep"]["checkpoint_every_s"] = 1.0
    path = tmp_path / "chunked.yaml"
    path.write_text(yaml.safe_dump(chunked))
    run_snakemake(tmp_path, "--configfile", str(path), "-j1", "results/steep/h6/com.h5")
    com, attrs = h5io.read(tmp_path / "results/steep/h6/com.h5")
    t, x, v = np.asarray(com["time"]), np.asarray(com["x_com"]), np.asarray(com["v_com"])
    width = float(attrs["width_d"]) * float(attrs["d"])
    assert x[-1] > 512 * width, "the test must cross more than 512 box widths"
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    assert np.max(np.abs(x - integral)) < 0.01 * x[-1]

    unchunked = tmp_path / "unchunked"
    unchunked.mkdir()
    path = unchunked / "unchunked.yaml"
    path.write_text(yaml.safe_dump(FAST_LAYER))
    proc = run_snakemake(unchunked, "--configfile", str(path), "-j1", "results/steep/h6/com.h5", check=False)
    assert proc.returncode != 0 and "image flags wrapped" in proc.stdout + proc.stderr
    assert not (unchunked / "results/steep/h6/lammps").exists()
