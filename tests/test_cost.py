"""Run-time requests for SLURM, from the measured cost model."""
import pytest

from analysis.dem.cost import cpu_seconds, runtime_minutes
from analysis.scenes import cases_from_config, load_config, validate_config


def _case(**scene):
    base = {"h_d": [24], "theta": [20], "width_d": [48], "duration_s": 30.0}
    base.update(scene)
    return cases_from_config(validate_config({"scenes": {"s": base}}))[0]


def test_cost_grows_with_thickness_width_and_duration():
    base = cpu_seconds(_case(), "flow")
    assert cpu_seconds(_case(h_d=[48]), "flow") > 1.8 * base
    assert cpu_seconds(_case(width_d=[96]), "flow") > 1.8 * base
    assert cpu_seconds(_case(duration_s=60.0), "flow") == pytest.approx(2 * base, rel=0.05)


def test_paper_case_is_hours_and_ranks_shorten_the_request():
    paper = load_config("config/paper.yaml")
    case = next(c for c in cases_from_config(paper) if c.scene == "acceleration" and c.h_d == 96)
    one = runtime_minutes(case, "flow", ranks=1)
    assert one > 60  # a cluster job, as the paper's fidelity is
    assert runtime_minutes(case, "flow", ranks=4) < one / 2


def test_bad_stage_and_ranks():
    with pytest.raises(ValueError, match="stage"):
        cpu_seconds(_case(), "fly")
    with pytest.raises(ValueError, match="ranks"):
        runtime_minutes(_case(), "flow", ranks=0)
