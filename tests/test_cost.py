"""analysis.dem.cost: the measured CPU model (analysis/dem/data/cost_model.json, a copy of bench/results/cost_model.json) and SLURM run-time requests."""
import json
import math
from pathlib import Path

import pytest

from analysis.dem import cost
from analysis.dem.contact import time_step
from analysis.scenes import cases_from_config, validate_config

PAPER_E = 1.31e10
SCALING = Path(__file__).resolve().parent.parent / "bench" / "results" / "scaling.csv"


def _case(**scene):
    base = {"h_d": [24], "theta": [20], "width_d": [48], "duration_s": 30.0}
    base.update(scene)
    return cases_from_config(validate_config({"scenes": {"s": base}}))[0]


# ----- predict_cpu_seconds ------------------------------------------------------------

def test_cpu_prediction_scales():
    base = cost.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 1.0)
    overhead = cost.CPU_OVERHEAD_S
    assert cost.predict_cpu_seconds(24, 48, 20.0, PAPER_E, 1.0) - overhead == pytest.approx(2 * (base - overhead),
                                                                                              rel=1e-4)
    # 10x the step: 10x fewer steps, each no cheaper (neighbour-list rebuilds)
    tenfold = cost.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 10.0)
    assert (base - overhead) / 10 <= tenfold - overhead < (base - overhead) / 5
    # E / 100 with the same dt_factor is the same dt in seconds
    assert cost.predict_cpu_seconds(24, 48, 10.0, PAPER_E / 100, 1.0) == pytest.approx(tenfold, rel=1e-6)
    classic = cost.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 1.0, pair_style="gran/hertz/history")
    factor = cost.PAIR_STYLE_COST["gran/hertz/history"]
    assert classic - overhead == pytest.approx(factor * (base - overhead), rel=1e-6)
    assert cost.predict_cpu_seconds(48, 48, 10.0, PAPER_E, 1.0) > 1.9 * (base - overhead)


def test_cpu_prediction_matches_the_measured_runs():
    """Every flow run of bench/results/scaling.csv, predicted from its size and duration alone."""
    import csv

    rows = [r for r in csv.DictReader(open(SCALING)) if r["stage"] == "flow"]
    assert rows
    for r in rows:
        predicted = cost.predict_cpu_seconds(float(r["h_d"]), float(r["width_d"]), float(r["sim_s"]), float(r["E"]),
                                             float(r["dt_factor"]), pair_style=r["pair_style"])
        assert predicted == pytest.approx(float(r["cpu_s"]), rel=0.35), (r["study"], r["fidelity"], r["h_d"])


def test_settle_prediction_is_of_the_measured_order():
    import csv

    rows = [r for r in csv.DictReader(open(SCALING)) if r["stage"] == "settle"]
    for r in rows:
        predicted = cost.predict_settle_cpu_seconds(float(r["h_d"]), float(r["width_d"]), float(r["E"]),
                                                    float(r["dt_factor"]), pair_style=r["pair_style"])
        assert 0.4 < predicted / float(r["cpu_s"]) < 2.5, (r["fidelity"], r["h_d"], r["width_d"])


def test_cpu_prediction_uses_the_one_time_step():
    dt = time_step(40, PAPER_E, 0.1, 2500.0)
    expected = ((cost.CPU_PER_ATOM_STEP + cost.CPU_PER_ATOM_STEP_PER_DT * dt) * cost.predicted_atoms(24, 48)
                * math.ceil(10.0 / dt) + cost.CPU_OVERHEAD_S)
    assert cost.predict_cpu_seconds(24, 48, 10.0, PAPER_E, 40) == pytest.approx(expected, rel=1e-3)


def test_cpu_prediction_rejects_nonsense():
    with pytest.raises(ValueError, match="duration_s"):
        cost.predict_cpu_seconds(24, 48, -1.0, PAPER_E, 1.0)
    with pytest.raises(ValueError, match="pair_style"):
        cost.predict_cpu_seconds(24, 48, 1.0, PAPER_E, 1.0, pair_style="hooke")


# ----- requests for a case ---------------------------------------------------------------

def test_cost_grows_with_thickness_width_and_duration():
    base = cost.cpu_seconds(_case(), "flow")
    assert cost.cpu_seconds(_case(h_d=[48]), "flow") > 1.8 * base
    assert cost.cpu_seconds(_case(width_d=[96]), "flow") > 1.8 * base
    assert cost.cpu_seconds(_case(duration_s=60.0), "flow") == pytest.approx(2 * base, rel=0.05)


def test_paper_numerics_case_is_hours_and_ranks_never_lengthen_the_request():
    """A 96 d x 96 d layer for 200 s at the paper's numerics (dt_factor 1, granular): a cluster job."""
    config = validate_config({"fidelities": {"paper": {"E": PAPER_E, "dt_factor": 1}},
                              "scenes": {"s": {"h_d": [96], "theta": [17], "width_d": [96], "duration_s": 200.0,
                                               "fidelity": "paper"}}})
    case = cases_from_config(config)[0]
    one = cost.runtime_minutes(case, "flow", ranks=1)
    assert one > 60  # a cluster job, as the paper's fidelity is
    four = cost.runtime_minutes(case, "flow", ranks=4)
    assert four <= one
    if cost.MPI_EFFICIENCY is not None:  # measured by the suite's ranks study
        assert four < one / 2


def test_bad_stage_and_ranks():
    with pytest.raises(ValueError, match="stage"):
        cost.cpu_seconds(_case(), "fly")
    with pytest.raises(ValueError, match="ranks"):
        cost.runtime_minutes(_case(), "flow", ranks=0)


# ----- the file it reads -------------------------------------------------------------------

def test_missing_model_file_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="snakemake -s bench/Snakefile"):
        cost.load_model(tmp_path / "cost_model.json")


def test_incomplete_model_file_names_the_key(tmp_path):
    model = json.loads(cost.MODEL_FILE.read_text())
    del model["settle"]["s_per_d2"]
    path = tmp_path / "cost_model.json"
    path.write_text(json.dumps(model))
    with pytest.raises(KeyError, match=r"settle.\['s_per_d2'\]|settle.s_per_d2"):
        cost.load_model(path)


# ----- speed: neighbour-list builds of a fast layer (the timing study) ----------------------

def test_speed_factor_is_one_at_rest_and_linear_in_the_surface_displacement_per_skin():
    dt = time_step(40, PAPER_E, 0.1, 2500.0)
    assert cost.speed_factor(0.0, dt) == 1.0
    s10, s20 = cost.speed_factor(10.0, dt) - 1, cost.speed_factor(20.0, dt) - 1
    assert s20 == pytest.approx(2 * s10, rel=1e-12)
    assert cost.speed_factor(20.0, dt, skin_d=0.6) - 1 == pytest.approx(s10, rel=1e-12)  # twice the skin
    assert cost.speed_factor(10.0, 2 * dt) - 1 == pytest.approx(s20, rel=1e-12)  # twice the step
    if cost.MODEL["speed"].get("source") != "not measured":
        assert s20 > 0.05  # measured: a 20 m/s surface costs more per atom-step than a layer at rest


def test_expected_surface_speed_is_the_one_mode_theory_over_the_bagnold_ratio():
    import theory

    case = _case(h_d=[48], theta=[20])
    rh = theory.Rheology(**case.steady_rheology)
    v_inf = theory.steady_com_velocity(4.8, 0.1, 20, rh)
    T = theory.acceleration_time(4.8, 0.1, 20, rh)
    # long after T: the steady surface speed (Bagnold: v_COM = 3/5 u_s)
    assert cost.expected_surface_speed(case, 1e4 * T) == pytest.approx(v_inf / 0.6, rel=2e-4)
    # the time mean over [0, T] of v_inf (1 - exp(-t/T)) is v_inf / e
    assert cost.expected_surface_speed(case, T) == pytest.approx(v_inf / math.e / 0.6, rel=1e-9)
    assert cost.expected_surface_speed(_case(theta=[14]), 100.0) == 0.0  # below repose: a slow layer


def test_a_fast_case_costs_more_than_the_slow_model_says():
    case = _case(h_d=[96], theta=[17], width_d=[96], duration_s=300.0)
    num = case.numerics
    slow = cost.predict_cpu_seconds(96, 96, 300.0, num["E"], num["dt_factor"], pair_style=num["pair_style"])
    fast = cost.cpu_seconds(case, "flow")
    dt = time_step(num["dt_factor"], num["E"], 0.1, 2500.0)
    u = cost.expected_surface_speed(case, 300.0)
    assert fast - cost.CPU_OVERHEAD_S == pytest.approx((slow - cost.CPU_OVERHEAD_S) * cost.speed_factor(u, dt),
                                                       rel=1e-9)


def test_a_flat_plane_adds_its_seconds_at_half_the_speed_reached():
    slope = _case(duration_s=30.0)
    both = _case(stages="slope+flat", slope_stop="distance", H_com=[1.0], duration_s=30.0, flat_max_s=10.0)
    num = both.numerics
    flat = cost.predict_cpu_seconds(24, 48, 10.0, num["E"], num["dt_factor"], pair_style=num["pair_style"],
                                    u_surface=0.5 * cost._speed_reached(both))
    assert cost.cpu_seconds(both, "flow") == pytest.approx(cost.cpu_seconds(slope, "flow") + flat
                                                           - cost.CPU_OVERHEAD_S, rel=1e-9)
    with pytest.raises(ValueError, match="u_surface"):
        cost.predict_cpu_seconds(24, 48, 1.0, PAPER_E, 1.0, u_surface=-1.0)
