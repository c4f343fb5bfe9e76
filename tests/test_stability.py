"""analysis.dem.stability: the measured stability map, check_numerics and the CPU-time predictor."""
from __future__ import annotations

import math

import pytest

from analysis.dem import stability as st

PAPER_E = 1.31e10


# ----- check_numerics ------------------------------------------------------

def test_paper_fidelity_is_inside():
    assert st.check_numerics(PAPER_E, 1.0, 24, 0.05) == []
    assert st.check_numerics(PAPER_E, 1.0, 48, 0.05) == []


@pytest.mark.parametrize("E, dt_factor, h_d", [
    (1.31e10, 40, 24),     # proposed default fidelity (bench/results/pareto.csv)
    (1.31e10, 20, 48),
    (1.31e10, 10, 6),
    (3.3e9, 20, 24),
])
def test_measured_stable_points_pass(E, dt_factor, h_d):
    assert st.check_numerics(E, dt_factor, h_d, 0.05) == []


def test_time_step_far_above_the_boundary_is_refused_with_the_values():
    problems = st.check_numerics(PAPER_E, 1000, 24, 0.05)
    assert len(problems) == 1
    msg = problems[0]
    assert "dt_factor = 1000" in msg
    assert "E = 1.31e+10 Pa" in msg and "h = 24 d" in msg
    assert "lower dt_factor" in msg
    # the message states the largest stable value, which must itself pass
    limit = st.max_stable_dt_factor(PAPER_E, 24)
    assert f"{limit:.3g}" in msg
    assert st.check_numerics(PAPER_E, 0.99 * limit, 24, 0.05) == []


def test_measured_unstable_points_fail():
    # lost atoms in bench/results/stability.csv
    for E, dt_factor, h_d in st.MEASURED_UNSTABLE:
        problems = st.check_numerics(E, dt_factor, h_d, 0.5)
        assert any("dt_factor" in p for p in problems), (E, dt_factor, h_d)


def test_soft_thick_layer_is_refused_for_overlap():
    problems = st.check_numerics(1e7, 1.0, 48, 0.05)
    assert any("too soft" in p and "E = 1e+07 Pa" in p and "h = 48 d" in p and "max_overlap_d = 0.05" in p
               for p in problems)
    # the suggested E removes the overlap problem
    E_min = st.min_E_for_overlap(48, 0.05)
    assert not any("too soft" in p for p in st.check_numerics(1.01 * E_min, 1.0, 48, 0.05))
    assert any("too soft" in p for p in st.check_numerics(0.99 * E_min, 1.0, 48, 0.05))


def test_overlap_bounds_and_current_configs():
    # envelope above typical; the current default (24 d at 1.31e9) is accepted, 48 d refused
    assert st.predicted_max_overlap_d(1.31e9, 24, bound="envelope") > st.predicted_max_overlap_d(1.31e9, 24)
    assert st.check_numerics(1.31e9, 20, 24, 0.05) == []
    assert st.check_numerics(1.31e9, 10, 12, 0.05) == []      # config/tiny.yaml
    msg = st.check_numerics(1.31e9, 20, 48, 0.05)[0]
    assert "safe:" in msg and "E = 1.31e+09 Pa" in msg


def test_overlap_grows_with_load():
    assert st.predicted_max_overlap_d(1.31e9, 48) > st.predicted_max_overlap_d(1.31e9, 24)
    assert st.predicted_max_overlap_d(1.31e9, 24) > st.predicted_max_overlap_d(1.31e10, 24)
    # the measured failure of the old default: 48 d at 1.31e9 Pa exceeded 5 % d
    assert st.check_numerics(1.31e9, 20, 48, 0.05) != []


def test_boundary_is_monotonic_in_load():
    assert st.max_stable_dt_factor(1.31e10, 6) > st.max_stable_dt_factor(1.31e10, 48)
    assert st.max_stable_dt_factor(1.31e10, 24) > st.max_stable_dt_factor(1.31e8, 24)


@pytest.mark.parametrize("bad", [0, -1, math.nan, math.inf])
def test_bad_inputs_are_reported_not_raised(bad):
    problems = st.check_numerics(PAPER_E, bad, 24, 0.05)
    assert problems and "dt_factor" in problems[0]


# ----- predict_cpu_seconds ------------------------------------------------

def test_cpu_prediction_scales():
    base = st.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 1.0)
    assert st.predict_cpu_seconds(24, 48, 20.0, PAPER_E, 1.0) == pytest.approx(2 * base, rel=0.01)
    # 10x the step: 10x fewer steps, each a little dearer (more neighbour-list rebuilds)
    tenfold = st.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 10.0)
    assert base / 10 < tenfold < base / 8
    # E / 100 with the same dt_factor is the same dt in seconds
    assert st.predict_cpu_seconds(24, 48, 10.0, PAPER_E / 100, 1.0) == pytest.approx(tenfold, rel=1e-6)
    classic = st.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 1.0, pair_style="gran/hertz/history")
    assert classic == pytest.approx(0.59 * base, rel=0.01)
    assert st.predict_cpu_seconds(24, 96, 10.0, PAPER_E, 1.0) == pytest.approx(2 * base, rel=0.05)
    assert st.predict_cpu_seconds(48, 48, 10.0, PAPER_E, 1.0) > 1.9 * base


@pytest.mark.parametrize("h_d, width_d, duration_s, E, dt_factor, measured_cpu_s", st.MEASURED_CPU)
def test_cpu_prediction_matches_measurements(h_d, width_d, duration_s, E, dt_factor, measured_cpu_s):
    predicted = st.predict_cpu_seconds(h_d, width_d, duration_s, E, dt_factor)
    assert predicted == pytest.approx(measured_cpu_s, rel=0.25)


def test_cpu_prediction_rejects_nonsense():
    with pytest.raises(ValueError, match="duration_s"):
        st.predict_cpu_seconds(24, 48, -1.0, PAPER_E, 1.0)
    with pytest.raises(ValueError, match="pair_style"):
        st.predict_cpu_seconds(24, 48, 1.0, PAPER_E, 1.0, pair_style="hooke")


def test_settle_prediction_is_of_the_measured_order():
    # measured: 84 s at paper fidelity, 1.9 s at dt_factor 40 (24 d x 48 d)
    assert 40 < st.predict_settle_cpu_seconds(24, 48, PAPER_E, 1.0) < 170
    assert 1.0 < st.predict_settle_cpu_seconds(24, 48, PAPER_E, 40.0) < 4.0


def test_outside_the_measured_map_is_reported():
    problems = st.check_numerics(1e6, 1.0, 48, 0.5)
    assert any("outside the measured stability map" in p for p in problems)


def test_stability_map_brackets_are_ordered():
    for (E, h), (lo, hi, why) in st.STABILITY_MAP.items():
        assert lo < hi and why in ("settle", "lost_atoms")
        assert st.max_stable_dt_factor(E, h) <= lo + 1e-9
