"""analysis.science.case_set: the predicted loop time of a case set (no LAMMPS): where each run's simulated
time comes from, and the correction by the measured runs of the same stop kind."""
from __future__ import annotations

import math

import pytest

from analysis.dem.cost import run_cpu_seconds
from analysis.scenes import cases_from_config, load_config
from analysis.science import case_set
from snake_helpers import TINY


@pytest.fixture(scope="module")
def cases():
    return cases_from_config(load_config(TINY))


def test_simulated_time_of_each_stop_kind(cases):
    by = {c.slope_stop: c for c in cases}
    dur = by["duration"]
    assert case_set.simulated_seconds(dur) == (dur.duration_s, "duration_s")
    st = by["steady"]
    assert case_set.simulated_seconds(st) == (st.duration_s, "bound duration_s")
    assert case_set.simulated_seconds(st, {(st.scene, st.name): {"simulated_s": 12.5, "loop_s": 3.0}}) == (
        12.5, "measured")
    dist = by["distance"]
    sim, src = case_set.simulated_seconds(dist)
    assert src == "paper's law (solver)" and 0 < sim < dist.duration_s + dist.flat_max_s


def test_measured_runs_correct_the_rest_of_their_kind(cases):
    steady = [c for c in cases if c.slope_stop == "steady"]
    one = steady[0]
    pred = run_cpu_seconds(one, 10.0)
    measured = {(one.scene, one.name): {"simulated_s": 10.0, "loop_s": 2.0 * pred}}
    rows, s = case_set.predict(cases, measured)
    by = {(r["scene"], r["case"]): r for r in rows}
    assert s["R"]["steady"] == pytest.approx(2.0) and s["R"]["duration"] == 1.0
    assert by[(one.scene, one.name)]["expected_s"] == pytest.approx(2.0 * pred)
    other = next(r for r in rows if r["slope_stop"] == "steady" and r["case"] != one.name)
    assert math.isnan(other["measured_s"]) and other["expected_s"] == pytest.approx(2.0 * other["predicted_s"])
    assert s["expected_s"] == pytest.approx(sum(r["expected_s"] for r in rows))
    assert s["n_cases"] == len(cases) and s["n_measured"] == 1
