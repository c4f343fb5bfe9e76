"""analysis.dem.stability: the measured stability map (analysis/dem/data/stability_map.json, a copy of bench/results/stability_map.json) and check_numerics."""
from __future__ import annotations

import json
import math

import pytest

from analysis.dem import stability as st
from analysis.scenes import cases_from_config, load_config

PAPER_E = 1.31e10


# ----- the configs of the project lie inside the map ------------------------------------

@pytest.mark.parametrize("name", ["config.yaml", "tiny.yaml", "paper.yaml"])
def test_project_configs_pass(name):
    config = load_config(f"config/{name}")
    assert st.check_cases(config, cases_from_config(config)) == []


def test_paper_fidelity_is_inside():
    assert st.check_numerics(PAPER_E, 1.0, 24, 0.05) == []
    assert st.check_numerics(PAPER_E, 1.0, 48, 0.05) == []


# ----- the map against its own measurements ---------------------------------------------

def test_boundary_never_exceeds_a_measured_stable_factor():
    for (E, h), (lo, hi, why) in st.STABILITY_MAP.items():
        assert lo < hi and why in ("settle", "lost_atoms", "flat_ke", "nan")
        assert st.max_stable_dt_factor(E, h) <= lo + 1e-9


def test_measured_blowups_are_refused():
    assert st.MEASURED_UNSTABLE, "the map lists no run that lost atoms"
    for E, dt_factor, h_d in st.MEASURED_UNSTABLE:
        problems = st.check_numerics(E, dt_factor, h_d, 0.5)
        assert any("dt_factor" in p for p in problems), (E, dt_factor, h_d)


def test_boundary_at_a_cell_is_its_measured_value_exactly():
    """dt_factor 60 measured stable at 24 d must pass, not fail by a rounding of 59.99999."""
    running = math.inf
    for (E, h), (lo, _hi, _why) in sorted(st.STABILITY_MAP.items(), key=lambda kv: st.load(*kv[0])):
        running = min(running, lo)
        assert st.max_stable_dt_factor(E, h) == running
        assert not any("dt_factor" in p for p in st.check_numerics(E, running, h, 0.5))


def test_measured_stable_factors_of_each_cell_pass():
    """The largest stable factor of every cell passes where the boundary is not lowered by a thicker cell."""
    for (E, h), (lo, _hi, _why) in st.STABILITY_MAP.items():
        limit = st.max_stable_dt_factor(E, h)
        assert not any("dt_factor" in p for p in st.check_numerics(E, limit, h, 0.5))
        assert any("dt_factor" in p for p in st.check_numerics(E, 1.01 * limit, h, 0.5))


def test_boundary_is_monotonic_in_load():
    assert st.max_stable_dt_factor(PAPER_E, 6) >= st.max_stable_dt_factor(PAPER_E, 48)
    assert st.max_stable_dt_factor(PAPER_E, 24) > st.max_stable_dt_factor(PAPER_E / 100, 24)


# ----- messages ---------------------------------------------------------------------------

def test_time_step_far_above_the_boundary_is_refused_with_the_values():
    problems = st.check_numerics(PAPER_E, 1000, 24, 0.05)
    assert len(problems) == 1
    msg = problems[0]
    assert "dt_factor = 1000" in msg
    assert "E = 1.31e+10 Pa" in msg and "h = 24 d" in msg
    assert "lower dt_factor" in msg
    limit = st.max_stable_dt_factor(PAPER_E, 24)
    assert f"{limit:.3g}" in msg
    assert st.check_numerics(PAPER_E, 0.99 * limit, 24, 0.05) == []


def test_soft_thick_layer_is_refused_for_overlap():
    problems = st.check_numerics(1e7, 1.0, 48, 0.05)
    assert any("too soft" in p and "E = 1e+07 Pa" in p and "h = 48 d" in p and "max_overlap_d = 0.05" in p
               for p in problems)
    # the suggested E removes the overlap problem, and just below it the problem is back
    E_min = st.min_E_for_overlap(48, 0.05)
    assert not any("too soft" in p for p in st.check_numerics(1.01 * E_min, 1.0, 48, 0.05))
    assert any("too soft" in p for p in st.check_numerics(0.99 * E_min, 1.0, 48, 0.05))
    msg = next(p for p in st.check_numerics(0.99 * E_min, 1.0, 48, 0.05) if "too soft" in p)
    assert "safe:" in msg


def test_overlap_envelope_covers_the_fit_and_grows_with_load():
    assert st.predicted_max_overlap_d(1.31e9, 24, bound="envelope") > st.predicted_max_overlap_d(1.31e9, 24)
    assert st.predicted_max_overlap_d(1.31e9, 48) > st.predicted_max_overlap_d(1.31e9, 24)
    assert st.predicted_max_overlap_d(1.31e9, 24) > st.predicted_max_overlap_d(PAPER_E, 24)


@pytest.mark.parametrize("bad", [0, -1, math.nan, math.inf])
def test_bad_inputs_are_reported_not_raised(bad):
    problems = st.check_numerics(PAPER_E, bad, 24, 0.05)
    assert problems and "dt_factor" in problems[0]


def test_outside_the_measured_map_is_reported():
    problems = st.check_numerics(1e6, 1.0, 48, 0.5)
    assert any("outside the measured stability map" in p for p in problems)


# ----- the file it reads -------------------------------------------------------------------

def test_missing_map_file_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="snakemake -s bench/Snakefile"):
        st.load_map(tmp_path / "stability_map.json")


def test_incomplete_map_file_names_the_key(tmp_path):
    smap = json.loads(st.MAP_FILE.read_text())
    del smap["overlap"]["exponent"]
    path = tmp_path / "stability_map.json"
    path.write_text(json.dumps(smap))
    with pytest.raises(KeyError, match="overlap.exponent"):
        st.load_map(path)


def test_unstable_config_is_refused_naming_the_scene():
    config = {"fidelities": {"bad": {"E": 1.31e10, "dt_factor": 1000}},
              "scenes": {"s": {"h_d": [24], "theta": [20], "fidelity": "bad"}}}
    with pytest.raises(ValueError, match=r"scenes.s \(fidelity 'bad', h_d = 24\)"):
        st.validate_runs(config)
    config["allow_unstable"] = True
    with pytest.warns(UserWarning, match="allow_unstable"):
        st.validate_runs(config)


def test_stronger_gravity_loads_the_layer_like_a_thicker_one():
    """The stable map is a function of rho_p g h / E: doubling g is doubling h."""
    E = 1.31e9
    assert st.max_stable_dt_factor(E, 24, g=2 * 9.81) == st.max_stable_dt_factor(E, 48)
    assert st.predicted_max_overlap_d(E, 24, g=2 * 9.81) == pytest.approx(st.predicted_max_overlap_d(E, 48))
    heavy = st.check_numerics(E, 30, 24, 0.05, g=4 * 9.81)
    assert heavy and [m.replace("h = 24 d", "h = 96 d") for m in heavy] == st.check_numerics(E, 30, 96, 0.05)
    assert st.check_numerics(E, 30, 24, 0.05) != heavy
