"""The validation study's paired statistics on synthetic run records (no LAMMPS: well under a second).

Records are built as ``lrobench.runs.run_group`` writes them (a settle record and one
record per flow with its COM series), with curves whose paired differences are known:
identical runs, a fidelity a few per cent faster in every seed, a slope+flat run whose
measure is the distance to rest.  Also the bench config checks of the study.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from lrobench.docs import accuracy
from lrobench.performance import paired, validation
from lrobench.suite import Suite
from lrobench.tables import read_csv

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"

REF, FID = "paper", "dt40_hh"
SLOPE, FLAT = "v_slope", "v_flat"
SCENES = {SLOPE: "slope", FLAT: "slope+flat"}
T = np.linspace(0.0, 3.0, 61)  # [s]


def _flow(scene: str, fidelity: str, seed: int, t, v, x=None, stage=None, cpu_s: float = 10.0) -> dict:
    """A flow record of lrobench.runs.run_flow with the COM series (t [s], v [m/s], x [m])."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))]) if x is None else np.asarray(x)
    stage = np.ones_like(t) if stage is None else np.asarray(stage, float)
    return {"scene": scene, "case": f"h24_s{seed}", "fidelity": fidelity, "seed": seed, "packing": f"h24_w48_s{seed}",
            "h_d": 24.0, "width_d": 48.0, "theta": 20.0, "atoms": 1206, "E": 1.31e10,
            "dt_factor": 1.0 if fidelity == REF else 40.0,
            "pair_style": "granular" if fidelity == REF else "gran/hertz/history",
            "steps": 1000, "cpu_s": cpu_s, "max_overlap_d": 0.01, "date": f"2026-01-0{seed}T00:00:00+00:00",
            "lammps_version": "test", "raw": f"raw/{scene}/{fidelity}/{seed}",
            "com": {"t": t.tolist(), "x_com": x.tolist(), "v_com": v.tolist(), "ke": (0.5 * v**2).tolist(),
                    "stage": stage.tolist()}}


def _record(seed: int, flows: list[dict]) -> dict:
    return {"study": "validation", "flows": flows,
            "settle": {"fidelity": REF, "packing": f"h24_w48_s{seed}", "cpu_s": 50.0}}


def _v(seed: int) -> np.ndarray:
    """Reference v_COM(t) [m/s] of a seed: seeds differ by tens of per cent (seed-to-seed scatter)."""
    return (0.8 + 0.3 * seed) * (1.0 - np.exp(-T / 1.5))


def _slope_records(factors) -> list[dict]:
    """One record per seed: the reference and a fidelity whose v_COM is factor x the reference's."""
    return [_record(s, [_flow(SLOPE, REF, s, T, _v(s), cpu_s=100.0), _flow(SLOPE, FID, s, T, f * _v(s), cpu_s=2.0)])
            for s, f in enumerate(factors, start=1)]


def _summary(records, scenes=None) -> tuple[list[dict], list[dict]]:
    rows = validation.paired_rows(records, REF, [FID], scenes or {SLOPE: "slope"})
    return rows, validation.summary_rows(rows, tolerance=0.02, resolution=0.01)


def test_identical_runs_give_zero_difference_not_resolved():
    rows, (s,) = _summary(_slope_records([1.0, 1.0, 1.0]))
    assert [r["r"] for r in rows] == [0.0, 0.0, 0.0]
    assert (s["r"], s["r_se"]) == (0.0, 0.0)
    assert s["resolved"] is False and s["within_tolerance"] is True and s["resolution_met"] is True
    assert s["cpu_ratio"] == pytest.approx(50.0)


def test_a_fidelity_3_percent_faster_in_every_seed_is_resolved():
    rows, (s,) = _summary(_slope_records([1.028, 1.03, 1.032]))
    assert [r["r"] for r in rows] == pytest.approx([0.028, 0.03, 0.032], abs=1e-12)
    assert s["r"] == pytest.approx(0.03, abs=1e-12)
    assert s["r_se"] == pytest.approx(0.002 / math.sqrt(3), rel=1e-9)
    assert s["resolved"] is True
    assert s["within_tolerance"] is False  # 3 % + 2 SE > 2 %
    assert s["resolution_met"] is True
    # v_COM(T): the same 3 %, also as an absolute paired difference [m/s]
    assert s["r2"] == pytest.approx(0.03, abs=1e-12)
    assert s["diff2"] == pytest.approx(np.mean([(f - 1) * _v(k)[-1] for k, f in
                                                zip((1, 2, 3), (1.028, 1.03, 1.032))]), rel=1e-9)


def test_pairing_beats_independent_seeds_and_the_unpaired_se_is_sqrt2_sd_over_sqrt_n():
    rows, (s,) = _summary(_slope_records([1.01, 0.99, 1.0]))
    ref = np.array([r["value_ref"] for r in rows])
    assert ref == pytest.approx([_v(k).mean() for k in (1, 2, 3)], rel=0.02)  # time means of the seeds' curves
    assert s["unpaired_se"] == pytest.approx(math.sqrt(2) * np.std(ref, ddof=1) / math.sqrt(3), rel=1e-12)
    assert s["unpaired_r_se"] == pytest.approx(s["unpaired_se"] / s["value_ref"], rel=1e-12)
    assert s["r_se"] < 0.1 * s["unpaired_r_se"]
    assert s["resolved"] is False and s["within_tolerance"] is True


def test_resolution_aim_fails_when_the_seeds_scatter():
    _, (s,) = _summary(_slope_records([1.04, 0.97, 1.0, 0.99]))
    assert s["r_se"] > 0.01
    assert s["resolution_met"] is False and s["within_tolerance"] is False and s["resolved"] is False


def test_a_time_step_front_gives_one_row_per_fidelity_each_paired_with_the_reference():
    fine = "dt10_hh"
    records = [_record(s, [_flow(SLOPE, REF, s, T, _v(s), cpu_s=100.0), _flow(SLOPE, FID, s, T, 0.7 * _v(s)),
                           _flow(SLOPE, fine, s, T, 0.99 * _v(s), cpu_s=8.0)]) for s in (1, 2, 3)]
    rows = validation.paired_rows(records, REF, [fine, FID], {SLOPE: "slope"})
    assert [(r["fidelity"], r["seed"]) for r in rows] == [(fine, 1), (fine, 2), (fine, 3), (FID, 1), (FID, 2), (FID, 3)]
    s_fine, s_default = validation.summary_rows(rows, tolerance=0.02, resolution=0.01)
    assert s_fine["fidelity"] == fine and s_fine["r"] == pytest.approx(-0.01) and s_fine["cpu_ratio"] == 12.5
    assert s_default["r"] == pytest.approx(-0.3) and s_default["resolved"] is True  # SE 0: |r| > 2 SE
    assert s_fine["within_tolerance"] is True and s_default["within_tolerance"] is False
    md = validation.markdown([s_fine, s_default])
    assert md.startswith(f"`{fine}` (dt_factor") and f"| {SLOPE} | slope | 24 | 48 | 20 | {fine} |" in md
    with pytest.raises(ValueError, match="no run of"):
        validation.paired_rows(records, REF, ["dt20_hh"], {SLOPE: "slope"})


def test_one_seed_gives_no_verdict():
    _, (s,) = _summary(_slope_records([1.05]))
    assert math.isnan(s["r_se"]) and s["resolved"] is None and s["within_tolerance"] is None


def _flat_run(seed: int, fidelity: str, scale: float, t_rest: float) -> dict:
    """Slope until t = 1 s, then the flat plane until at rest at ``t_rest``; x scaled by ``scale``."""
    t = np.concatenate([np.linspace(0.0, 1.0, 21), np.linspace(1.0, t_rest, 21)[1:]])
    stage = np.where(np.arange(t.size) < 21, 1.0, 2.0)  # the deck records the slope's end on stage 1
    x = scale * (1.0 + 0.1 * seed) * np.where(t <= 1.0, t**2, 1.0 + 0.5 * (1 - ((t_rest - t) / (t_rest - 1)) ** 2))
    v = np.gradient(x, t)
    v[-1] = 0.0
    return _flow(FLAT, fidelity, seed, t, v, x=x, stage=stage)


def test_slope_flat_measure_is_the_distance_to_rest():
    # the fidelity stops 1 % short in every seed and 0.1 s later; its velocity series plays no part
    records = [_record(s, [_flat_run(s, REF, 1.0, 2.0), _flat_run(s, FID, 0.99, 2.1)]) for s in (1, 2, 3)]
    rows, (s,) = _summary(records, {FLAT: "slope+flat"})
    assert s["measure"] == "distance" and s["measure2"] == "t_rest"
    for k, r in zip((1, 2, 3), rows):
        assert r["value_ref"] == pytest.approx(1.5 * (1.0 + 0.1 * k))  # x(rest) - x(0)
        assert r["flat_distance_ref"] == pytest.approx(0.5 * (1.0 + 0.1 * k))  # from the last slope sample
        assert r["value2_ref"] == pytest.approx(2.0) and r["value2"] == pytest.approx(2.1)
    assert s["r"] == pytest.approx(-0.01) and s["r_se"] == pytest.approx(0.0, abs=1e-12)
    assert s["r_flat"] == pytest.approx(-0.01) and s["r2"] == pytest.approx(0.05)
    assert s["resolved"] is True and s["within_tolerance"] is True


def test_a_slope_flat_run_not_at_rest_on_the_flat_plane_is_refused():
    ref, fid = _flat_run(1, REF, 1.0, 2.0), _flat_run(1, FID, 1.0, 2.0)
    fid["com"]["stage"] = [1.0] * len(fid["com"]["stage"])
    with pytest.raises(ValueError, match="does not end on the flat plane"):
        validation.paired_rows([_record(1, [ref, fid])], REF, [FID], {FLAT: "slope+flat"})


def test_a_record_shared_by_two_scenes_gives_one_row_per_scene():
    rec = _record(1, [_flow(SLOPE, REF, 1, T, _v(1)), _flow(SLOPE, FID, 1, T, _v(1)),
                      _flat_run(1, REF, 1.0, 2.0), _flat_run(1, FID, 1.02, 2.0)])
    rows = validation.paired_rows([rec], REF, [FID], SCENES)
    assert [(r["scene"], r["measure"]) for r in rows] == [(SLOPE, "v_mean"), (FLAT, "distance")]
    assert rows[0]["r"] == 0.0 and rows[1]["r"] == pytest.approx(0.02)
    with pytest.raises(ValueError, match="no run of"):
        validation.paired_rows([_record(1, [_flow(SLOPE, REF, 1, T, _v(1))])], REF, [FID], SCENES)


def test_tables_and_the_document_say_not_resolved_never_zero(tmp_path):
    import json

    paths = []
    for i, rec in enumerate(_slope_records([1.0, 1.0, 1.0])):
        p = tmp_path / f"r{i}.json"
        p.write_text(json.dumps(rec))
        paths.append(str(p))
    out = {k: tmp_path / f"validation{k}" for k in ("_runs.csv", ".csv", ".md")}
    validation.validation_tables(paths, out["_runs.csv"], out[".csv"], out[".md"], REF, [FID], {SLOPE: "slope"},
                                 tolerance=0.02, resolution=0.01)
    (row,) = read_csv(out[".csv"])
    assert list(row) == validation.COLUMNS and row["resolved"] == "False"
    assert len(read_csv(out["_runs.csv"])) == 3
    caption = out[".md"].read_text().splitlines()[0]
    assert f"`{FID}`" in caption and f"reference `{REF}`" in caption
    text = accuracy.verdicts(row)
    assert "not resolved" in text and "aim is met" in text
    # the section of performance.md comes from the files alone
    section = "\n".join(accuracy.validation_section({"validation": [str(p) for p in out.values()]}))
    assert "Validation of the default fidelity where it is hardest" in section and "not resolved" in section


def test_shared_helpers_give_pareto_its_numbers():
    ref, run = _flow(SLOPE, REF, 1, T, _v(1)), _flow(SLOPE, FID, 1, T, 1.05 * _v(1))
    d = paired.velocity_difference(run, ref, paired.common_span([ref, run]))
    assert d["rel_dv_mean"] == pytest.approx(0.05) and d["rel_l2"] == pytest.approx(0.05)
    assert paired.verdicts(0.05, 0.01, 0.02) == {"resolved": True, "within_tolerance": False}
    assert paired.verdicts(0.0, math.nan, 0.02, 0.01) == {"resolved": None, "within_tolerance": None,
                                                          "resolution_met": None}


# ----- the bench config of the study ------------------------------------------------------
TINY = BENCH / "config" / "tiny.yaml"


def _tiny() -> dict:
    return yaml.safe_load(TINY.read_text())


def test_validation_groups_share_packings_and_keep_records_unique():
    suite = Suite(_tiny())
    spec = suite.studies["validation"]
    groups = suite.groups["validation"]
    assert len({g.record for g in groups.values()}) == len(groups)
    cases = [c for g in groups.values() for c in g.flows]
    expected = sum(len(suite.cases(name, spec["reference"])) for name in spec["scenes"])
    assert len(cases) == (1 + len(spec["fidelities"])) * expected  # every case at the reference and each fidelity
    for (settle_with, packing), g in groups.items():
        assert settle_with == spec["reference"] and {c.packing for c in g.flows} == {packing}
        dirs = [g.run_dir(c) for c in g.flows]
        assert len(set(dirs)) == len(dirs)
    # the validation packings are settled once, with the pareto study's where they coincide
    assert ("ref", "h6_w8_s1") in suite.packings and suite.packings[("ref", "h6_w8_s1")].scene == "pareto"


@pytest.mark.parametrize("edit, message", [
    (lambda c: c["bench"]["studies"]["validation"].update(scenes=["val_slope", "nope"]),
     r"bench.studies.validation.scenes: 'nope' is not a scene"),
    (lambda c: c["bench"]["studies"]["validation"].update(fidelities=["dt20_hh", "nonexistent"]),
     r"bench.studies.validation: fidelity 'nonexistent'"),
    (lambda c: c["fidelities"].update(soft={"E": 1.31e8, "dt_factor": 5, "max_overlap_d": 0.5})
     or c["bench"]["studies"]["validation"].update(fidelities=["dt20_hh", "soft"]),
     r"bench.studies.validation.fidelities\[1\]: 'soft' has E = 1.31e\+08 Pa.*one stiffness"),
    (lambda c: c["bench"]["studies"]["validation"].update(fidelities=["ref", "dt20_hh"]),
     r"bench.studies.validation.fidelities: 'ref' is the reference itself"),
    (lambda c: c["bench"]["studies"]["validation"].update(default="dt10"),
     r"bench.studies.validation.default: 'dt10' is not one of bench.studies.validation.fidelities"),
    (lambda c: c["scenes"]["val_slope"].update(theta=[20, 24]),
     r"bench.studies.validation.scenes: scene 'val_slope' sweeps theta"),
])
def test_bad_validation_config_is_refused_naming_the_key(edit, message):
    config = _tiny()
    edit(config)
    with pytest.raises(ValueError, match=message):
        Suite(config)
