"""analysis.dem.stage_bounds: the expected stop of a stage, its constants recomputed from the
tracked flow runs of make paper (bench/results/paper_cost_check.csv; no LAMMPS)."""
from __future__ import annotations

import csv
import statistics
from pathlib import Path

import pytest
import theory

from analysis.dem import stage_bounds
from analysis.scenes import cases_from_config, load_config

ROOT = Path(__file__).resolve().parent.parent
CHECK = ROOT / "bench" / "results" / "paper_cost_check.csv"


def _paper_cases():
    return {(c.scene, c.name): c for c in cases_from_config(load_config(ROOT / "config" / "paper.yaml"))}


# The steady window the tracked runs were made with (config/paper.yaml of that run: Figure 3's scene
# 3 T, since shortened to 2 T; the steady scene the schema's default 5 T): the CSV does not record it.
RUN_STEADY_MIN_T = {"acceleration": 3.0, "steady": 5.0}


def test_expected_stop_offsets_are_the_medians_of_the_paper_runs():
    cases = _paper_cases()
    steady, flat = [], []
    with open(CHECK) as fh:
        for row in csv.DictReader(fh):
            c = cases[(row["scene"], row["case"])]
            seconds = float(row["simulated_s"])
            if c.slope_stop == "steady":
                steady.append(seconds / c.acceleration_time_s - RUN_STEADY_MIN_T[c.scene])
                continue
            d, g = c.material["d"], c.material["g"]
            rh = theory.Rheology(**c.steady_rheology)
            t_exit = theory.slope_exit_time(c.H_com, c.h_d * d, d, c.theta, rh, g=g)
            flat.append((seconds - t_exit) / theory.flat_transient_time(c.h_d * d, d, c.theta, rh, g=g))
    assert len(steady) == 18 and len(flat) == 49
    assert stage_bounds.STEADY_EXTRA_T == pytest.approx(statistics.median(steady), abs=0.05)
    assert stage_bounds.FLAT_EXTRA_TBAR == pytest.approx(statistics.median(flat), abs=0.005)


def test_expected_stage_within_its_bound_and_ordered_by_thickness():
    cases = _paper_cases()
    acc = {c.h_d: c for c in cases.values() if c.scene == "acceleration"}
    expected = {h: stage_bounds.expected_stage_s(c) for h, c in acc.items()}
    assert expected[96] == pytest.approx((acc[96].steady_min_T + stage_bounds.STEADY_EXTRA_T) * acc[96].acceleration_time_s)
    assert expected[24] < expected[48] < expected[72] < expected[96] <= stage_bounds.stage_bound_s(acc[96], "flow")
    for c in cases.values():
        assert 0 < stage_bounds.expected_stage_s(c) <= stage_bounds.stage_bound_s(c, "flow")
