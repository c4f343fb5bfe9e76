"""profiles/slurm and the SLURM requests of the LAMMPS rules (analysis.dem.job_request).

Every rule that launches LAMMPS (found in workflow/rules/*.smk by its `mpi=` resource) must get
one CPU per MPI task and its launcher from the profile and compute its own `runtime`; the
requests of the collapse, slide, threshold and plane-shear decks use run_flow's margin, cover the
deck's whole step budget, and the measured-wall factors are the envelopes, over the tracked runs,
of the loop wall time over the model's CPU for the steps each run took; every tracked run, taken
to its caps at its own wall time per step, fits in its request.
No LAMMPS, no snakemake: the dry run with the profile is in docs/cluster.md.
"""
import csv
import math
import re
from pathlib import Path

import pytest
import yaml

from analysis.dem import collapse, cost, job_request, packing, shear, slide, slide_cost, threshold
from analysis.dem.contact import time_step
from analysis.scenes import (cases_from_config, collapse_cases_from_config, load_config, shear_cases_from_config,
                             slide_cases_from_config, threshold_cases_from_config, validate_config)
from analysis.science import shear_costs

ROOT = Path(__file__).resolve().parents[1]
PROFILE = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())
KNOWN_LAMMPS_RULES = {"settle", "run_flow", "collapse_run", "slide_run", "threshold_run", "run_shear"}


def _rule_resources() -> dict[str, str]:
    """Rule name -> the text of its `resources:` block, for every rule of workflow/rules/*.smk."""
    out = {}
    for path in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        for block in re.split(r"^rule ", path.read_text(), flags=re.M)[1:]:
            name, body = block.split(":", 1)
            m = re.search(r"^    resources:\n((?:        .*\n)+)", body, flags=re.M)
            out[name.strip()] = m.group(1) if m else ""
    return out


def _lammps_rules() -> dict[str, str]:
    return {name: res for name, res in _rule_resources().items() if re.search(r"^\s*mpi=", res, flags=re.M)}


def test_the_lammps_rules_are_found():
    assert set(_lammps_rules()) >= KNOWN_LAMMPS_RULES
    assert "slide_summary" in _rule_resources() and "slide_summary" not in _lammps_rules()


@pytest.mark.parametrize("rule", sorted(_lammps_rules()))
def test_every_lammps_rule_gets_one_cpu_per_task_and_its_launcher(rule):
    # threads become --cpus-per-task: with `threads: ranks` a job would ask for ranks x ranks CPUs
    assert PROFILE["set-threads"].get(rule) == 1, f"profiles/slurm: set-threads.{rule}: 1 missing"
    assert "mpi" in PROFILE["set-resources"].get(rule, {}), f"profiles/slurm: set-resources.{rule}.mpi missing"


@pytest.mark.parametrize("rule", sorted(_lammps_rules()))
def test_every_lammps_rule_computes_its_runtime(rule):
    # else it gets the profile's default runtime and a long run is killed by the queue
    assert re.search(r"^\s*runtime=", _lammps_rules()[rule], flags=re.M), f"rule {rule}: no runtime resource"


# ----- the margin -------------------------------------------------------------------------

def _incline(**scene):
    base = {"h_d": [24], "theta": [20], "width_d": [48], "duration_s": 30.0}
    base.update(scene)
    return cases_from_config(validate_config({"scenes": {"s": base}}))[0]


@pytest.mark.parametrize("ranks", [1, 2, 4])
@pytest.mark.parametrize("stage", ["settle", "flow"])
def test_the_request_has_run_flows_margin(stage, ranks):
    for case in (_incline(), _incline(h_d=[96], width_d=[96], duration_s=200.0)):
        assert (job_request.request_minutes(cost.cpu_seconds(case, stage), ranks)
                == cost.runtime_minutes(case, stage, ranks))


def test_request_minutes_floor_ranks_and_bad_input():
    assert job_request.request_minutes(0.0) == 5
    assert job_request.request_minutes(6000.0) == math.ceil(1.5 * 100) + 2
    assert job_request.request_minutes(6000.0, ranks=4) <= job_request.request_minutes(6000.0, ranks=1)
    with pytest.raises(ValueError, match="ranks"):
        job_request.request_minutes(10.0, ranks=0)
    with pytest.raises(ValueError, match="cpu_s"):
        job_request.request_minutes(float("nan"))
    with pytest.raises(TypeError, match="collapse, slide, threshold or shear"):
        job_request.runtime_minutes(_incline())


# ----- the deck budgets -------------------------------------------------------------------

def _atoms_in(data: Path) -> int:
    return next(int(line.split()[0]) for line in data.read_text().splitlines() if line.endswith(" atoms"))


def _dt(case) -> float:
    return time_step(case.numerics["dt_factor"], case.numerics["E"], case.material["d"], case.material["rho_p"])


def test_collapse_budget_is_every_atom_of_the_data_for_the_decks_caps(tmp_path):
    case = collapse_cases_from_config(load_config(ROOT / "config" / "collapse.yaml"))[0]
    collapse.write_initial(case, tmp_path / "initial.data", tmp_path / "in.collapse.lmp")
    column = collapse.column_packing(case)
    g = case.material["g"]
    seconds = collapse.FILL_MAX_S + math.sqrt(2 * column.yhi / g) + 0.5 + case.collapse_max_s
    expected = job_request.per_atom_step_s(case.numerics, case.material) * _atoms_in(tmp_path / "initial.data") \
        * seconds / _dt(case) + cost.CPU_OVERHEAD_S
    assert job_request.collapse_cpu_seconds(case) == pytest.approx(expected, rel=1e-3)


def test_slide_budget_uses_slide_costs_atom_step_and_covers_its_prediction(tmp_path):
    cases = slide_cases_from_config(load_config(ROOT / "config" / "slide.yaml"))
    for case in (cases[0], cases[-1]):
        slide.write_initial(case, tmp_path / "initial.data", tmp_path / "in.slide.lmp")
        pred = slide_cost.predicted_cpu_seconds(case)
        assert pred["atoms"] == _atoms_in(tmp_path / "initial.data")
        per = job_request.per_atom_step_s(case.numerics, case.material)
        # slide_cost's slow layer, with the cost model's factor for the case's neighbour skin
        skin = cost.neighbour_factor(case.numerics["skin_d"])
        assert per / skin * pred["atoms"] * pred["steps"] + cost.CPU_OVERHEAD_S == pytest.approx(pred["cpu_s"],
                                                                                                rel=1e-9)
        slope = slide.slope_packing(case)
        seconds = slide.FILL_MAX_S + slide.fill_min_s(slope, case.material["g"]) + case.slide_max_s
        assert job_request.slide_cpu_seconds(case) == pytest.approx(
            per * pred["atoms"] * seconds / _dt(case) + cost.CPU_OVERHEAD_S, rel=1e-3)
        assert job_request.slide_cpu_seconds(case) > pred["cpu_s"]  # the caps, not the typical run


def test_threshold_budget_is_settle_cap_plus_preparation_and_test(tmp_path):
    cases = threshold_cases_from_config(load_config(ROOT / "config" / "threshold.yaml"))
    for case in (next(c for c in cases if c.protocol == "start"), next(c for c in cases if c.protocol == "stop")):
        threshold.write_initial(case, tmp_path / "initial.data", tmp_path / "in.threshold.lmp")
        atoms = _atoms_in(tmp_path / "initial.data")
        p = packing.loose_packing(case.h_d, case.width_d, case.material["d"], case.seed)
        fall = math.sqrt(2 * (p.yhi - p.ylo) / case.material["g"]) + 0.5
        slow = job_request.per_atom_step_s(case.numerics, case.material)
        moving = job_request.per_atom_step_s(case.numerics, case.material, u_surface=case.v_flow / 0.6)
        assert moving > slow
        expected = (slow * (threshold.SETTLE_MAX_S + fall) + moving * threshold.upper_bound_s(case)) * atoms / _dt(case)
        # the deck rounds the preparation and the test up to whole averaging blocks
        got = job_request.threshold_cpu_seconds(case) - cost.CPU_OVERHEAD_S
        assert expected <= got * (1 + 1e-6) and got < 1.05 * expected


def test_a_slide_at_the_papers_time_step_asks_for_more_than_the_profiles_default():
    config = load_config(ROOT / "config" / "slide.yaml")
    for fid in config["fidelities"].values():
        fid["dt_factor"] = 1
    config["allow_unstable"] = True
    case = max(slide_cases_from_config(config), key=lambda c: c.H_d)
    minutes = job_request.runtime_minutes(case, 1)
    assert minutes > PROFILE["default-resources"]["runtime"]
    assert job_request.runtime_minutes(case, 4) <= minutes


# ----- the measured factors ---------------------------------------------------------------

def _shear_cases() -> dict:
    return {(c.scene, c.name): c for c in shear_cases_from_config(load_config(ROOT / "config" / "shear.yaml"))}


def _shear_runs() -> list[dict]:
    with open(ROOT / "docs" / "plane_shear" / "run_costs.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    cases = _shear_cases()
    missing = [(r["scene"], r["case"]) for r in rows if (r["scene"], r["case"]) not in cases]
    assert rows and not missing, f"docs/plane_shear/run_costs.csv: runs not in config/shear.yaml: {missing[:3]}"
    return rows


DECK_KINDS = {  # kind -> (docs table, config, cases)
    "collapse": ("spreading", "collapse.yaml", collapse_cases_from_config),
    "slide": ("slide", "slide_full.yaml", slide_cases_from_config),  # docs/slide/ is its run
    "threshold": ("threshold", "threshold.yaml", threshold_cases_from_config),
}


def _deck_runs(kind: str) -> list[tuple[dict, object]]:
    """(row of docs/<table>/cases.csv, its case) for every tracked run of ``kind``."""
    table, cfg, cases_of = DECK_KINDS[kind]
    cases = {(c.scene, c.name): c for c in cases_of(load_config(ROOT / "config" / cfg))}
    with open(ROOT / "docs" / table / "cases.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    missing = [(r["scene"], r["case"]) for r in rows if (r["scene"], r["case"]) not in cases]
    assert not missing, f"docs/{table}/cases.csv: runs not in config/{cfg}: {missing[:3]}"
    return [(r, cases[(r["scene"], r["case"])]) for r in rows]


def _threshold_steps(case) -> dict:
    """The threshold deck's step counts: settle cap and earliest end, preparation, test cap."""
    p = packing.loose_packing(case.h_d, case.width_d, case.material["d"], case.seed)
    v = threshold.threshold_values(case, p.yhi - p.ylo, p.n_flow)
    return {"settle_max": v["settle_max_steps"], "settle_min": round(v["t_min_s"] / _dt(case)),
            "prep": v.get("prep_steps", 0), "test_max": v["t_max_steps"]}


def _steps_taken_and_cap(kind: str, row: dict, case) -> tuple[int, int]:
    """Steps the tracked run took (threshold: settling at its earliest end, the preparation, the
    test for t_test_s) and the deck's step cap (every stage to its cap)."""
    if kind == "threshold":
        n = _threshold_steps(case)
        return (n["settle_min"] + n["prep"] + round(float(row["t_test_s"]) / _dt(case)),
                n["settle_max"] + n["prep"] + n["test_max"])
    if kind == "collapse":
        v = collapse.collapse_values(case, collapse.column_packing(case))
        return int(row["steps"]), v["fill_max_steps"] + v["collapse_max_steps"]
    v = slide.slide_values(case, slide.slope_packing(case))
    return int(row["steps"]), v["fill_max_steps"] + v["slide_max_steps"]


def _cpu_of_steps_taken(kind: str, row: dict, case) -> float:
    """The cost model's CPU seconds (the budget's atoms and CPU per atom-step) for the steps the run took."""
    if kind == "threshold":
        return job_request.threshold_cpu_seconds(case, float(row["t_test_s"]))
    return {"collapse": job_request.collapse_cpu_seconds,
            "slide": job_request.slide_cpu_seconds}[kind](case, _steps_taken_and_cap(kind, row, case)[0])


def _wall_over_budget(kind: str) -> float:
    """Largest measured loop_s / the model's CPU for the steps each run took, over the tracked
    runs of ``kind`` (a run stops well before its caps: the whole budget would dilute the factor)."""
    if kind == "shear":
        cases = _shear_cases()
        return max(float(r["loop_s"]) / job_request.shear_cpu_seconds(cases[(r["scene"], r["case"])], int(r["steps"]))
                   for r in _shear_runs())
    return max(float(r["loop_s"]) / _cpu_of_steps_taken(kind, r, c) for r, c in _deck_runs(kind))


@pytest.mark.parametrize("kind", sorted(job_request.WALL_OVER_BUDGET))
def test_wall_over_budget_is_the_envelope_of_the_tracked_runs(kind):
    measured = _wall_over_budget(kind)
    assert measured <= job_request.WALL_OVER_BUDGET[kind] < 1.1 * measured


def test_cpu_of_the_steps_taken_is_the_budgets_rate_for_those_steps():
    # the budget's atoms and CPU per atom-step, scaled to the steps: CPU minus overhead per step is
    # the same for the steps run as for the caps
    for kind in ("collapse", "slide"):
        row, case = _deck_runs(kind)[-1]
        taken, cap = _steps_taken_and_cap(kind, row, case)
        assert 0 < taken < cap
        full = {"collapse": job_request.collapse_cpu_seconds, "slide": job_request.slide_cpu_seconds}[kind](case)
        part = _cpu_of_steps_taken(kind, row, case)
        assert (part - cost.CPU_OVERHEAD_S) / taken == pytest.approx((full - cost.CPU_OVERHEAD_S) / cap, rel=1e-12)
    for row, case in (next(rc for rc in _deck_runs("threshold") if rc[1].protocol == p) for p in ("start", "stop")):
        p = packing.loose_packing(case.h_d, case.width_d, case.material["d"], case.seed)
        fall = math.sqrt(2 * (p.yhi - p.ylo) / case.material["g"]) + 0.5  # the deck's earliest settle end
        slow = job_request.per_atom_step_s(case.numerics, case.material)
        moving = job_request.per_atom_step_s(case.numerics, case.material, u_surface=case.v_flow / 0.6)
        prep = case.prep_tau * case.tau_s if case.protocol == "stop" else 0.0
        expected = (slow * fall + moving * (prep + float(row["t_test_s"]))) * (p.n_flow + p.n_base) / _dt(case)
        got = job_request.threshold_cpu_seconds(case, float(row["t_test_s"])) - cost.CPU_OVERHEAD_S
        # the deck rounds the preparation up to whole averaging blocks, t_min_s to the millisecond
        assert expected * (1 - 1e-3) <= got < 1.05 * expected
        assert got < job_request.threshold_cpu_seconds(case) - cost.CPU_OVERHEAD_S
    with pytest.raises(ValueError, match="t_test_s"):
        job_request.threshold_cpu_seconds(case, float("nan"))


@pytest.mark.parametrize("kind", sorted(DECK_KINDS))
def test_every_tracked_run_taken_to_its_caps_fits_in_its_request(kind):
    # at the run's own measured wall time per step, the deck's whole step budget ends before the
    # job's time limit (one rank, the largest request), so the deck fails at its own cap first
    over = []
    for row, case in _deck_runs(kind):
        taken, cap = _steps_taken_and_cap(kind, row, case)
        projected_s = float(row["loop_s"]) / taken * cap
        if not projected_s < 60 * job_request.runtime_minutes(case, 1):
            over.append((row["scene"], row["case"], round(projected_s), job_request.runtime_minutes(case, 1)))
    assert not over, f"{kind}: runs whose caps exceed the request (scene, case, s, min): {over[:5]}"


# ----- the plane-shear cell ---------------------------------------------------------------

def test_shear_budget_is_every_grain_of_the_data_for_the_decks_cap(tmp_path):
    cases = list(_shear_cases().values())
    for case in (cases[0], cases[-1], next(c for c in cases if c.grains > 400)):
        shear.render_shear(case, tmp_path / "shear.data", tmp_path / "in.shear.lmp")
        atoms = _atoms_in(tmp_path / "shear.data")
        deck = (tmp_path / "in.shear.lmp").read_text()
        cap, chunk = map(int, re.search(r"budget shear from_step 0 to_step (\d+) chunk (\d+)", deck).groups())
        # the cap: whole blocks, the first to reach max_strain at the imposed rate
        strain_per_step = case.shear_rate * _dt(case)
        assert cap % chunk == 0
        assert cap * strain_per_step >= case.max_strain * (1 - 1e-9) > (cap - chunk) * strain_per_step
        expected = job_request.per_atom_step_s(case.numerics, case.material) * atoms * cap + cost.CPU_OVERHEAD_S
        assert job_request.shear_cpu_seconds(case) == pytest.approx(expected, rel=1e-9)


def test_shear_rule_asks_job_request_and_covers_every_tracked_run_at_its_cap():
    rule = next(name for name, res in _lammps_rules().items() if "shear_runtime_minutes" in res)
    assert rule == "run_shear" and re.search(r"^\s*tasks=1,", _lammps_rules()[rule], flags=re.M)
    common = (ROOT / "workflow" / "rules" / "common.smk").read_text()
    assert "job_request import runtime_minutes" in common and "1.2e-7" not in common
    cases = _shear_cases()
    for r in _shear_runs():
        case = cases[(r["scene"], r["case"])]
        minutes = job_request.runtime_minutes(case, 1)
        assert minutes == job_request.request_minutes(job_request.WALL_OVER_BUDGET["shear"]
                                                      * job_request.shear_cpu_seconds(case))
        # the measured wall time per step, run to the deck's cap, fits in the request
        cap = shear.shear_values(case)["max_steps"]
        assert float(r["loop_s"]) / int(r["steps"]) * cap < 60 * minutes


def test_shear_run_costs_are_the_h5_attributes(tmp_path):
    h5py = pytest.importorskip("h5py")
    for name, steps, cpu in (("I0.1_s2", 1000, 4.0), ("I0.01_s1", 2000, 10.0)):
        (tmp_path / "sc" / name).mkdir(parents=True)
        with h5py.File(tmp_path / "sc" / name / "shear.h5", "w") as f:
            f.attrs.update({"scene": "sc", "case": name, "fidelity": "fast", "I_target": float(name[1:-3]),
                            "seed": int(name[-1]), "n_grains": 400, "steady_step": steps, "cpu_s": cpu,
                            "loop_s": 2 * cpu})
    rows = shear_costs.write_run_costs(tmp_path, tmp_path / "out" / "run_costs.csv")
    assert [r["case"] for r in rows] == ["I0.01_s1", "I0.1_s2"]
    with open(tmp_path / "out" / "run_costs.csv", newline="") as fh:
        back = list(csv.DictReader(fh))
    assert [r["steps"] for r in back] == ["2000", "1000"]
    assert float(back[0]["cpu_per_grain_step_s"]) == pytest.approx(10.0 / 400 / 2000, rel=1e-3)
    assert float(back[1]["wall_per_grain_step_s"]) == pytest.approx(8.0 / 400 / 1000, rel=1e-3)
    with h5py.File(tmp_path / "sc" / "I0.1_s2" / "shear.h5", "a") as f:
        f.attrs["cpu_s"] = "none"
    with pytest.raises(ValueError, match="cpu_s"):
        shear_costs.write_run_costs(tmp_path, tmp_path / "out" / "again.csv")
    with pytest.raises(FileNotFoundError):
        shear_costs.write_run_costs(tmp_path / "out", tmp_path / "x.csv")
