"""The I range each flow of the figures visits (analysis.science.flow_ranges), from tiny tracked-like files."""
import json

import pytest

from analysis.science.flow_ranges import flow_ranges


def test_ranges_of_the_flows(tmp_path):
    cases = [{"theta": 17.0, "I_bulk_min": 0.035, "I_bulk_max": 0.07},
             {"theta": 21.0, "I_bulk_min": 0.12, "I_bulk_max": 0.18}]
    (tmp_path / "rh.json").write_text(json.dumps({"cases": cases}))
    (tmp_path / "f3.csv").write_text("scene,group,theta\nacceleration,h24,17\nacceleration,h48,17\n")
    (tmp_path / "f5.csv").write_text("group,I_exit_mean\na,0.02\nb,0.15\nc,nan\n")
    r = flow_ranges(tmp_path / "rh.json", tmp_path / "f3.csv", tmp_path / "f5.csv")
    assert r["steady incline flows (calibration)"] == (0.035, 0.18)
    assert r["Figure 3 plateaus (17°: steady flows at that angle)"] == (0.035, 0.07)
    assert r["Figure 3 start-up (from rest)"] == (0.0, 0.07)
    assert r["flat plane, Figures 4-5 (exit I down to rest)"] == (0.0, pytest.approx(0.15))
    assert list(flow_ranges(tmp_path / "rh.json")) == ["steady incline flows (calibration)"]  # tables absent
