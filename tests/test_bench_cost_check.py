"""The cost check of a workflow run (bench/lrobench/performance/cost_check.py) on a made-up results folder."""
import csv
import json
from pathlib import Path

import pytest

from analysis.dem.contact import time_step
from analysis.dem.cost import (CPU_OVERHEAD_S, expected_surface_speed, predict_cpu_seconds,
                               run_cpu_seconds, slope_flat_split, speed_factor)
from analysis.scenes import cases_from_config, load_config, validate_config
from lrobench.performance import cost_check

ROOT = Path(__file__).resolve().parents[1]

TINY = ROOT / "config" / "tiny.yaml"


def test_ratio_is_measured_over_predicted_for_the_steps_run(tmp_path):
    case = cases_from_config(validate_config(load_config(TINY)))[0]
    num, mat = case.numerics, case.material
    steps = 12345
    seconds = steps * time_step(num["dt_factor"], num["E"], mat["d"], mat["rho_p"])
    # the prediction for the steps run: split at the theory's slope exit (a flat stage after it) ...
    predicted = run_cpu_seconds(case, seconds)
    t_slope, t_flat, u_flat = slope_flat_split(case, seconds)
    assert 0 < t_slope and t_slope + t_flat == pytest.approx(seconds)
    dt = time_step(num["dt_factor"], num["E"], mat["d"], mat["rho_p"])

    def slow(part_s):  # the slow layer's cost of part_s seconds, without the start-up
        return predict_cpu_seconds(case.h_d, case.width_d, part_s, num["E"], num["dt_factor"], d=mat["d"],
                                   rho_p=mat["rho_p"], pair_style=num["pair_style"],
                                   skin_d=num["skin_d"]) - CPU_OVERHEAD_S

    # ... each part the slow layer's cost times the speed factor of its speed, one start-up
    u = expected_surface_speed(case, t_slope)
    assert u > 0
    expected = slow(t_slope) * speed_factor(u, dt, num["skin_d"]) + CPU_OVERHEAD_S
    if t_flat > 0:
        assert 0 < u_flat
        expected += slow(t_flat) * speed_factor(u_flat, dt, num["skin_d"])
    assert predicted == pytest.approx(expected, rel=1e-9)
    run = tmp_path / "results" / case.scene / case.name / "lammps"
    run.mkdir(parents=True)
    (run / "run.json").write_text(json.dumps({"steps": steps, "loop_s": 3.0 * predicted, "atoms": 200}))
    # a run of a case the config does not have is left out
    other = tmp_path / "results" / "elsewhere" / "h1" / "lammps"
    other.mkdir(parents=True)
    (other / "run.json").write_text(json.dumps({"steps": 1, "loop_s": 1.0}))
    out = tmp_path / "check.csv"
    assert cost_check.main([str(tmp_path / "results"), str(TINY), "--csv", str(out)]) == 0
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 1 and rows[0]["case"] == case.name
    assert float(rows[0]["ratio"]) == pytest.approx(3.0, rel=1e-3)
    assert rows[0]["v_com_max"] in ("", "nan")  # no com.h5 next to it: not known


def test_empty_results_is_an_error(tmp_path):
    with pytest.raises(SystemExit, match="no finished flow run"):
        cost_check.main([str(tmp_path), str(TINY), "--csv", str(tmp_path / "x.csv")])
