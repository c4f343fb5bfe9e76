"""lrobench.performance.steady_window: the deck's steady test replayed on a series (no LAMMPS)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from analysis.dem.decks import steady_values, steps, time_step
from analysis.scenes import cases_from_config, validate_config
from lrobench.performance.steady_window import detector_stop, paired

NOISE = [(0.04, 0.37, 0.3), (0.03, 1.1, 1.0), (0.025, 2.3, 2.0), (0.02, 0.83, 4.0)]  # as test_steady_detector


def _case(min_T=4.0):
    config = validate_config({"fidelities": {"f": {"E": 1.31e10, "dt_factor": 40}},
                              "scenes": {"s": {"fidelity": "f", "h_d": [12], "theta": [22], "width_d": [32],
                                               "slope_stop": "steady", "steady_min_T": min_T, "steady_tol": 0.05,
                                               "duration_s": 40, "outputs": {"com_every_s": 0.05}}}})
    return cases_from_config(config)[0]


def _series(v0, rate, end_s, every_s=0.05):
    t = np.arange(1, int(end_s / every_s) + 1) * every_s
    return t, v0 + rate * t + sum(a * np.sin(2 * np.pi * t / p + ph) for a, p, ph in NOISE)


def _values(case):
    dt = time_step(case.material, case.numerics)
    return steady_values(case, dt, max(1, steps(case.outputs["com_every_s"], dt) // 10)), dt


def test_flat_series_stops_at_the_first_full_window():
    values, dt = _values(_case())
    t, v = _series(2.0, 0.0, 40)
    assert detector_stop(t, v, values, dt) == pytest.approx(values["steady_window"] * dt)


def test_rising_series_never_stops_and_a_shorter_window_stops_no_later():
    values, dt = _values(_case())
    t, v = _series(2.0, 0.02, 40)  # 8 % over the window: not steady
    assert math.isnan(detector_stop(t, v, values, dt))
    # approaching a plateau: the stop comes with the window, a shorter one no later
    t = np.arange(1, 1601) * 0.05
    v = 2.0 * -np.expm1(-t / 3.0) + 0.01 * np.sin(2 * np.pi * t / 0.37)
    stops = [detector_stop(t, v, _values(dataclasses.replace(_case(), steady_min_T=m))[0], dt) for m in (2, 4)]
    assert all(math.isfinite(s) for s in stops) and stops[0] <= stops[1]


def test_paired_differences_by_seed():
    rows = [{"seed": s, "steady_min_T": m, "v_inf": v, "T_fit": 1.0, "stop_s": stop, "reached": True}
            for s, m, v, stop in ((1, 3, 2.0, 100), (2, 3, 4.0, 120), (1, 2, 2.02, 80), (2, 2, 4.0, 90))]
    by_T = {p["steady_min_T"]: p for p in paired(rows, 3)}
    assert by_T[3]["v_inf"] == (0.0, 0.0)
    assert by_T[2]["v_inf"][0] == pytest.approx(0.005)  # (+1 % + 0 %) / 2
    assert by_T[2]["stop_s"][0] == pytest.approx((-0.2 - 0.25) / 2)
