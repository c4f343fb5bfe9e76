"""Deck rendering: every configured value lands in the deck, nothing unrequested does."""
import re

import pytest

from analysis.dem import decks
from analysis.scenes import cases_from_config, validate_config


def _case(**scene):
    base = {"h_d": [12], "theta": [24], "width_d": [16]}
    base.update(scene)
    config = validate_config({"fidelities": {"f": {"E": 2.5e9, "dt_factor": 7, "skin_d": 0.4}},
                              "scenes": {"s": {"fidelity": "f", **base}}})
    return cases_from_config(config)[0]


def _numbers(text):
    return [float(x) for x in re.findall(r"[-+]?\d+\.?\d*(?:[eE][-+]?\d+)?", text)]


def test_flow_deck_slope_only_has_no_flat_stage_profiles_or_dumps():
    case = _case(duration_s=5)
    text = decks.render("in.flow.lmp", decks.flow_values(case, h_top=1.2))
    assert "stage equal 2" not in text
    assert "ave/chunk" not in text
    assert "dump.lammpstrj" not in text
    assert "halt" not in text  # fixed duration: no stop condition
    assert f"run             {decks.steps(5, decks.time_step(case.material, case.numerics))}" in text


def test_flow_deck_carries_configured_values():
    case = _case(stages="slope+flat", slope_stop="distance", H_com=[0.75], v_stop=0.002,
                 outputs={"com_every_s": 0.04, "profiles_every_s": 0.2, "dumps_every_s": 0.4,
                          "profile_bin_d": 0.5})
    values = decks.flow_values(case, h_top=1.2)
    text = decks.render("in.flow.lmp", values)
    dt = decks.time_step(case.material, case.numerics)
    assert dt == pytest.approx(7 * 0.1 * 0.1 * (2500 / 2.5e9) ** 0.5)
    assert f"timestep        {dt}" in text
    assert "24.0*PI/180.0" in text  # theta
    assert f"v_x_com >= {case.slope_length}" in text
    assert "v_at_rest" in text and "abs(v_v_com)<0.002" in text
    assert f"ave/time {decks.steps(0.04, dt)} 1 {decks.steps(0.04, dt)}" in text
    assert f"bin/1d y 0.0 {0.5 * 0.1}" in text
    assert f"custom {decks.steps(0.4, dt)} dump.lammpstrj" in text
    assert "hertz/material 2500000000.0" in text  # E of the fidelity
    assert f"neighbor        {0.4 * 0.1}" in text  # skin
    assert "{{" not in text and "{%" not in text


def test_steady_deck_has_window_test():
    case = _case(slope_stop="steady", steady_window_s=2.0, duration_s=20, steady_tol=0.02)
    text = decks.render("in.flow.lmp", decks.flow_values(case, h_top=1.2))
    assert "ave window 2" in text
    assert "0.5*0.02" in text


def test_settle_deck_values():
    case = _case()
    values = decks.settle_values(case, box_height=2.0)
    text = decks.render("in.settle.lmp", values)
    assert "density/disc 2500.0" in text
    assert "fix             integrate flow nve/sphere disc" in text
    assert f"v_ke_per_mass<{values['ke_settled']}" in text
    assert "write_restart   settled.restart" in text


def test_missing_placeholder_is_an_error():
    import jinja2

    with pytest.raises(jinja2.UndefinedError):
        decks.render("in.settle.lmp", {"rho_p": 2500})


def test_classic_pair_style_is_selectable_per_fidelity():
    config = validate_config({"fidelities": {"f": {"pair_style": "gran/hertz/history"}},
                              "scenes": {"s": {"fidelity": "f", "h_d": [12], "theta": [24]}}})
    case = cases_from_config(config)[0]
    text = decks.render("in.flow.lmp", decks.flow_values(case, h_top=1.2))
    assert "pair_style      gran/hertz/history" in text
    assert "hertz/material" not in text
