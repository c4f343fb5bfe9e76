"""The cost model's skin terms against the paired skin check, which no fit has seen (no LAMMPS).

bench/results/skin_check_runs.csv ran each seed of two scenes with skin 0.3 d and 0.6 d, A/B
interleaved; its cpu_ratio column is CPU(0.3 d) / CPU(0.6 d).  The model (analysis.dem.cost:
fewer rebuilds at speed, more pairs in a larger skin) predicts that ratio from the case alone.
"""
from __future__ import annotations

import csv
import dataclasses
import statistics
from pathlib import Path

import pytest
import yaml

from analysis.dem.cost import run_cpu_seconds
from lrobench.suite import Suite

BENCH = Path(__file__).resolve().parent.parent / "bench"


def _merge(a: dict, b: dict) -> dict:
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            _merge(a[k], v)
        else:
            a[k] = v
    return a


@pytest.mark.parametrize("scene", ["skin_fast", "validation_flat"])
def test_predicted_skin_speedup_matches_the_paired_check(scene):
    config = _merge(yaml.safe_load((BENCH / "config" / "suite.yaml").read_text()),
                    yaml.safe_load((BENCH / "config" / "skin_check.yaml").read_text()))
    with open(BENCH / "results" / "skin_check_runs.csv") as fh:
        runs = [r for r in csv.DictReader(fh) if r["scene"] == scene]
    assert len(runs) >= 4
    case = Suite(config).cases(scene, runs[0]["reference"])[0]
    seconds = statistics.mean(float(r["t_end"]) for r in runs)
    ratios = [float(r["cpu_ratio"]) for r in runs]
    measured, se = statistics.mean(ratios), statistics.stdev(ratios) / len(ratios) ** 0.5

    def cpu(skin):
        return run_cpu_seconds(dataclasses.replace(case, numerics={**case.numerics, "skin_d": skin}), seconds)

    predicted = cpu(0.3) / cpu(0.6)
    # within 3 % of the measured speed-up (its standard error is 0.6-1 %)
    assert predicted == pytest.approx(measured, rel=0.03), (predicted, measured, se)
