"""Config validation and the cases table."""
import copy

import pytest
from snakemake_interface_common.exceptions import WorkflowError

from analysis.dem.stability import validate_config as validate_numerics
from analysis.scenes import cases_from_config, packings_from_cases, validate_config

BASE = {
    "scenes": {
        "sweep": {"h_d": [24, 48], "theta": [20, 22], "width_d": [48], "seed": [1]},
    }
}


def test_defaults_filled_and_cases_named_by_swept_parameters():
    config = validate_config(BASE)
    assert config["material"]["d"] == 0.1
    names = [c.name for c in cases_from_config(config)]
    assert names == ["h24_theta20", "h24_theta22", "h48_theta20", "h48_theta22"]


def test_single_valued_parameters_stay_out_of_names():
    config = validate_config({"scenes": {"acc": {"h_d": [48], "theta": [17]}}})
    assert [c.name for c in cases_from_config(config)] == ["h48"]


def test_packing_shared_across_angles():
    cases = cases_from_config(validate_config(BASE))
    packings = packings_from_cases(cases)
    assert sorted(p for _, p in packings) == ["h24_w48_s1", "h48_w48_s1"]


@pytest.mark.parametrize(
    "mutate, words",
    [
        (lambda c: c["scenes"]["sweep"].update(h_d=[-1]), ["h_d", "minimum"]),
        (lambda c: c["scenes"]["sweep"].update(theta="20"), ["theta", "array"]),
        (lambda c: c["scenes"]["sweep"].update(thickness=[3]), ["thickness"]),
        (lambda c: c.update(material={"mu_gg": "high"}), ["mu_gg"]),
        (lambda c: c["scenes"]["sweep"].update(theta=[70]), ["theta", "60"]),
    ],
)
def test_bad_config_names_the_key(mutate, words):
    config = copy.deepcopy(BASE)
    mutate(config)
    with pytest.raises(WorkflowError) as err:
        validate_config(config)
    text = str(err.value) + "".join(str(a) for a in err.value.args)
    for word in words:
        assert word in text


@pytest.mark.parametrize(
    "scene, message",
    [
        ({"h_d": [24], "theta": [20], "slope_stop": "distance"}, "needs scenes.s.H_com"),
        ({"h_d": [24], "theta": [20], "stages": "slope+flat"}, "needs slope_stop: distance"),
        ({"h_d": [24], "theta": [20], "H_com": [1]}, "only used with slope_stop: distance"),
        ({"h_d": [24, 24], "theta": [20]}, "repeated values"),
        ({"h_d": [24], "theta": [20], "fidelity": "nope"}, "'nope' is not defined"),
        ({"h_d": [24], "theta": [20], "slope_stop": "steady", "steady_window_s": 10, "duration_s": 20},
         "at least 3 steady windows"),
    ],
)
def test_semantic_errors(scene, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("+", r"\+")):
        validate_config({"scenes": {"s": scene}})


def test_restitution_needed_for_constant_restitution_model():
    with pytest.raises(ValueError, match="material.restitution"):
        validate_config({"material": {"damping": "coeff_restitution"}, "scenes": {"s": {"h_d": [1], "theta": [20]}}})


def test_slope_length():
    config = validate_config({"scenes": {"s": {"h_d": [24], "theta": [30], "H_com": [2.0],
                                               "slope_stop": "distance", "stages": "slope+flat"}}})
    (case,) = cases_from_config(config)
    assert case.slope_length == pytest.approx(4.0)
    assert case.has_flat


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml", "tiny.yaml"])
def test_shipped_configs_are_valid(name):
    from pathlib import Path

    from analysis.scenes import load_config

    config = load_config(Path(__file__).resolve().parent.parent / "config" / name)
    assert cases_from_config(config)


UNSTABLE = {"fidelities": {"f": {"E": 1.31e10, "dt_factor": 400}},
            "scenes": {"s": {"fidelity": "f", "h_d": [24], "theta": [20]}}}


def test_setting_outside_the_stable_map_is_refused_naming_the_values():
    with pytest.raises(ValueError) as err:
        validate_numerics(UNSTABLE)
    text = str(err.value)
    assert "scenes.s (fidelity 'f', h_d = 24)" in text and "dt_factor = 400" in text
    assert "allow_unstable" in text


def test_allow_unstable_runs_with_a_loud_warning(capsys):
    with pytest.warns(UserWarning, match="dt_factor = 400"):
        validate_numerics({**UNSTABLE, "allow_unstable": True})
    assert "WARNING (allow_unstable: true)" in capsys.readouterr().err
