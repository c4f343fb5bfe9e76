"""Flow thresholds: config checks, and tiny LAMMPS layers whose outcome is known (a steep slope
flows, a gentle one does not), run through analysis.dem.threshold (a few seconds each)."""
from __future__ import annotations

import json

import pytest

from analysis.dem import threshold
from analysis.scenes import ConfigError, threshold_cases_from_config, validate_config

FAST = {"fast": {"E": 1.31e10, "dt_factor": 40, "pair_style": "gran/hertz/history", "skin_d": 0.6}}


def _config(**scene):
    base = {"protocol": "start", "fidelity": "fast", "grid": [{"theta": 20, "h_d": [4]}], "seed": [1],
            "width_d": 24}
    return {"fidelities": FAST, "threshold": {"thr": {**base, **scene}}}


def _case(**scene):
    return threshold_cases_from_config(validate_config(_config(**scene)))[0]


def test_cases_are_the_grid_crossed_with_seeds():
    cases = threshold_cases_from_config(validate_config(_config(
        grid=[{"theta": 17, "h_d": [4, 6.5]}, {"theta": 19, "h_d": [3]}], seed=[1, 2])))
    assert [c.name for c in cases] == ["h4_theta17_s1", "h4_theta17_s2", "h6.5_theta17_s1", "h6.5_theta17_s2",
                                       "h3_theta19_s1", "h3_theta19_s2"]
    c = cases[0]
    assert c.tau_s == pytest.approx((0.4 / 9.81) ** 0.5)
    assert c.v_flow == pytest.approx(0.1 * (9.81 * 0.1) ** 0.5)
    assert c.outcomes == ("flows", "stays")
    assert c.settings("run") != cases[1].settings("run")


@pytest.mark.parametrize("scene, key, rule", [
    ({"protocl": "stop"}, r"threshold\.thr\.protocl", "unknown key"),
    ({"protocol": "stopp"}, r"threshold\.thr\.protocol", "is not one of"),
    ({"protocol": "stop"}, r"threshold\.thr\.theta_prep", "needed by protocol 'stop'"),
    ({"theta_prep": 30}, r"threshold\.thr\.theta_prep", "only used by protocol 'stop'"),
    ({"protocol": "stop", "theta_prep": 20}, r"threshold\.thr\.grid\[0\]\.theta", "not below theta_prep"),
    ({"protocol": "stop", "theta_prep": 26, "window_tau": 300}, r"threshold\.thr\.window_tau", "not shorter"),
    ({"onset_min_tau": 500}, r"threshold\.thr\.onset_min_tau", "not shorter"),
    ({"v_stop_gd": 0.5}, r"threshold\.thr\.v_stop_gd", "below v_flow_gd"),
    ({"width_d": 4}, r"threshold\.thr\.width_d", "narrower"),
    ({"grid": [{"theta": 17, "h_d": [4, 4]}]}, r"threshold\.thr\.grid\[0\]\.h_d", "repeated"),
    ({"grid": [{"theta": 17, "h_d": [4]}, {"theta": 17, "h_d": [5]}]}, r"threshold\.thr\.grid", "listed twice"),
    ({"grid": [{"theta": 17, "hd": [4]}]}, r"threshold\.thr\.grid\[0\]", "h_d"),
    ({"fidelity": "fats"}, r"threshold\.thr\.fidelity", "not defined"),
])
def test_bad_threshold_config_names_the_key_and_the_rule(scene, key, rule):
    with pytest.raises(ConfigError, match=key) as err:
        validate_config(_config(**scene))
    assert rule in str(err.value)


def _run(tmp_path, **scene) -> dict:
    case = _case(**scene)
    folder = tmp_path / case.name
    folder.mkdir()
    threshold.write_initial(case, folder / "initial.data", folder / "in.threshold.lmp")
    out = threshold.run_threshold(case, folder / "in.threshold.lmp", folder / "initial.data", folder / "lammps")
    assert json.loads((folder / "lammps" / "outcome.json").read_text())["outcome"] == out["outcome"]
    return out


# a 4 d layer: far above its threshold at 28 deg (tan 28 = 0.53, twice the grains' mu_s), far
# below it at 8 deg (tan 8 = 0.14): the outcome does not depend on the seed
@pytest.mark.lammps
def test_tilted_from_rest_a_steep_layer_flows(tmp_path):
    out = _run(tmp_path, grid=[{"theta": 28, "h_d": [4]}], t_max_tau=20, onset_min_tau=3)
    assert out["outcome"] == "flows" and out["flowing"] == 1
    assert out["v_com_end"] > out["v_flow"] and 3 <= out["t_test_tau"] < 20
    assert 3.5 < out["h_measured_d"] < 4.5


@pytest.mark.lammps
def test_tilted_from_rest_a_gentle_layer_stays(tmp_path):
    out = _run(tmp_path, grid=[{"theta": 8, "h_d": [4]}], t_max_tau=8, onset_min_tau=2)
    assert out["outcome"] == "stays" and out["flowing"] == 0
    assert out["v_com_max"] < out["v_flow"] and out["t_test_tau"] == pytest.approx(8, rel=0.02)


@pytest.mark.lammps
def test_brought_from_a_flow_a_gentle_layer_stops(tmp_path):
    out = _run(tmp_path, protocol="stop", theta_prep=28, prep_tau=6, grid=[{"theta": 8, "h_d": [4]}],
               t_max_tau=40, window_tau=3)
    assert out["outcome"] == "stops" and out["flowing"] == 0
    assert out["v_com_max"] > out["v_flow"]  # it did flow at theta_prep
    assert out["v_rms_window"] < out["v_stop"] and out["t_test_tau"] < 40


@pytest.mark.lammps
def test_brought_from_a_flow_a_steep_layer_keeps_flowing(tmp_path):
    out = _run(tmp_path, protocol="stop", theta_prep=28, prep_tau=6, grid=[{"theta": 26, "h_d": [4]}],
               t_max_tau=10, window_tau=3)
    assert out["outcome"] == "flows" and out["flowing"] == 1
    assert out["v_com_end"] > out["v_flow"] and out["t_test_tau"] == pytest.approx(10, rel=0.1)
