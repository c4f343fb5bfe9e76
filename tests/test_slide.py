"""Finite slide: config, the initial slope and layer, one tiny LAMMPS run end to end, the enforced stop."""
from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from analysis.dem import slide
from analysis.dem.launch import LammpsRunError
from analysis.dem.packing import TYPE_BASE, TYPE_FLOW
from analysis.dem.slide_cost import predicted_cpu_seconds
from analysis.post.slide import write_slide_deposit
from analysis.scenes import ConfigError, slide_cases_from_config, validate_config
from snake_helpers import run_snakemake

FAST = {"fast": {"E": 1.31e10, "dt_factor": 40, "pair_style": "gran/hertz/history", "skin_d": 0.6}}


def _config(**scene):
    return {"fidelities": FAST,
            "slide": {"sl": {"fidelity": "fast", "H_d": [16], "theta": [30], "thickness_ratio": 0.25, **scene}}}


def _case(**scene):
    return slide_cases_from_config(validate_config(_config(**scene)))[0]


# ----- config ---------------------------------------------------------------------------


def test_a_slide_only_config_gives_named_cases():
    cases = slide_cases_from_config(validate_config(_config(H_d=[16, 32], theta=[25, 30], seed=[1, 2])))
    assert [c.name for c in cases][:3] == ["H16_t25_s1", "H16_t25_s2", "H16_t30_s1"]
    assert len(cases) == 8
    c = cases[2]
    assert c.h_layer_d == 4 and c.area_nominal_d2 == pytest.approx(4 * 16 / math.sin(math.radians(30)))
    assert c.rest_min_s == pytest.approx(3.0 * math.sqrt(1.6 / 9.81))
    assert c.settings("run") != cases[3].settings("run") and "description" not in c.run_attributes()


@pytest.mark.parametrize("scene, key", [
    ({"fidelity": "fats"}, "slide.sl.fidelity"),
    ({"theta": [30, 70]}, r"slide.sl.theta[1]"),
    ({"H_d": [8]}, "slide.sl.H_d[0]"),
    ({"valley_length_d": 5}, "slide.sl.valley_length_d"),
    ({"seed": [1, 1]}, "slide.sl.seed"),
    ({"thickness": 0.2}, "slide.sl.thickness"),
    ({"slide_max_s": -1}, "slide.sl.slide_max_s"),
    ({"thickness_ratio": 2}, "slide.sl.thickness_ratio"),
    ({"outputs": {"series_every_s": 0.1, "dumps_every_s": 0.05}}, "slide.sl.outputs.dumps_every_s"),
])
def test_bad_slide_config_names_the_key(scene, key):
    import re

    with pytest.raises(ConfigError, match=re.escape(key)):
        validate_config(_config(**scene))


def test_the_example_config_validates_and_its_cost_is_predicted():
    from analysis.scenes import load_config
    from snake_helpers import ROOT

    cases = slide_cases_from_config(load_config(ROOT / "config" / "slide.yaml"))
    assert {c.theta for c in cases} >= {20, 30, 35}
    areas = [c.area_nominal_d2 for c in cases if c.theta == 30]
    assert math.log10(max(areas) / min(areas)) >= 1.5  # the 1.5 decades of volume
    small = predicted_cpu_seconds(_case())
    assert small["grains"] == slide.slope_packing(_case()).n_flow and 0 < small["cpu_s"] < 60


# ----- the initial slope and layer ---------------------------------------------------------


def test_initial_layer_is_overlap_free_on_the_slope_between_wall_and_gate():
    from scipy.spatial import cKDTree

    case = _case(H_d=[24], theta=[25])
    sl = slide.slope_packing(case)
    d, th = case.material["d"], math.radians(25)
    flow = sl.atom_type == TYPE_FLOW
    r = sl.diameter / 2
    pts = np.column_stack([sl.x, sl.y])
    pairs = cKDTree(pts).query_pairs(1.2 * d, output_type="ndarray")
    pairs = pairs[flow[pairs[:, 0]] | flow[pairs[:, 1]]]  # glued grains touch each other by construction
    gap = np.hypot(*(pts[pairs[:, 0]] - pts[pairs[:, 1]]).T) - r[pairs[:, 0]] - r[pairs[:, 1]]
    assert gap.min() > 0
    # every grain right of the back wall's face and above the slope line (through (d, H))
    assert np.all(sl.x[flow] - r[flow] > sl.x_wall)
    n = (sl.x - sl.x_wall) * math.sin(th) + (sl.y - case.H) * math.cos(th)
    assert np.all(n[flow] > d)
    # the foot where tan(theta) says, the valley floor on y = 0 to the box end
    assert sl.x_foot == pytest.approx(sl.x_wall + case.H / math.tan(th))
    valley = (sl.atom_type == TYPE_BASE) & (sl.y == 0)
    assert (sl.x + r)[valley].max() == pytest.approx(sl.xhi, rel=1e-9)
    assert sl.n_flow == pytest.approx(0.8 * case.area_nominal_d2 / (math.pi / 4 * 1.0133), rel=0.02)


# ----- LAMMPS: one tiny slide end to end, and the enforced stop ----------------------------


@pytest.mark.lammps
def test_tiny_slide_comes_to_rest_beyond_the_foot_and_is_measured(tmp_path):
    case = _case()
    data, deck = tmp_path / "initial.data", tmp_path / "in.slide.lmp"
    info = slide.write_initial(case, data, deck)
    text = deck.read_text()
    assert "{{" not in text and "delete_atoms    group gate" in text and "vector 0.0 -1.0 0.0" in text
    summary = slide.run_slide(case, deck, data, tmp_path / "lammps")
    ke_rest = case.ke_rest_gd * case.material["g"] * case.material["d"]
    assert summary["at_rest"]["ke"] < ke_rest and summary["at_rest"]["time"] >= case.rest_min_s
    assert summary["max_overlap_d"] < case.numerics["max_overlap_d"]
    m = write_slide_deposit(case, tmp_path / "lammps", tmp_path / "deposit.h5")
    assert m["n_grains"] == info["n_flow"]
    assert m["toe"] > m["x_foot"] + 2 * case.material["d"]  # the toe ran out into the valley
    assert m["y_com_f"] < m["y_com_i"] and m["L_com"] > 0
    assert m["L"] == pytest.approx(m["R_i"] + m["L_com"] + m["R_f"])
    with h5py.File(tmp_path / "deposit.h5") as f:
        assert f["x_com"].attrs["units"] == "m" and f.attrs["case"] == case.name
        assert f["grain_n_release"].shape == f["grain_x"].shape
        assert f["x_com"][0] == pytest.approx(m["x_com_i"], abs=0.05)  # the series starts at the release
        assert math.isfinite(f.attrs["ke_foot"]) and f.attrs["t_foot"] > 0


@pytest.mark.lammps
def test_not_at_rest_within_slide_max_s_fails_and_publishes_nothing(tmp_path):
    case = _case(slide_max_s=0.05, rest_min_tau=0)
    data, deck = tmp_path / "initial.data", tmp_path / "in.slide.lmp"
    slide.write_initial(case, data, deck)
    with pytest.raises(LammpsRunError, match="not at rest"):
        slide.run_slide(case, deck, data, tmp_path / "lammps")
    assert not (tmp_path / "lammps").exists()


@pytest.mark.workflow
def test_the_slide_target_is_in_the_dag(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("fidelities: {fast: {E: 1.31e10, dt_factor: 40, pair_style: gran/hertz/history}}\n"
                   "slide: {sl: {fidelity: fast, H_d: [16], theta: [25, 30], seed: [1, 2]}}\n")
    proc = run_snakemake(tmp_path, "-n", "slide", "--configfile", str(cfg))
    out = proc.stdout + proc.stderr
    for rule, count in (("slide_run", 4), ("slide_deposit", 4), ("slide_summary", 1)):
        assert any(line.split() == [rule, str(count)] for line in out.splitlines()), out[-2000:]
