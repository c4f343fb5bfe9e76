"""The tracked benchmark results agree with each other and with what reads them.

Each fitted constant of analysis.dem.cost / analysis.dem.stability comes from a
tracked JSON of bench/results/; these tests refit the JSON from the tracked
summary CSVs (so nobody edits a constant by hand), regenerate docs/performance.md
from the tracked files (so nobody edits it by hand either), and check that the
default fidelity the Pareto study justifies is the one config/config.yaml uses.
No LAMMPS: seconds.
"""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
import yaml

from lrobench import docs
from lrobench.performance import cost_fit, pareto, stability
from lrobench.suite import Suite
from lrobench.tables import num, read_csv

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"
RESULTS = BENCH / "results"

SUITE_CONFIG = yaml.safe_load((BENCH / "config" / "suite.yaml").read_text())
STUDIES = SUITE_CONFIG["bench"]["studies"]


def _close(a, b, rel=1e-9, path="") -> None:
    """Recursive comparison of JSON values (floats to ``rel``)."""
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            _close(a[k], b[k], rel, f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, rel, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=rel, abs=1e-300), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_cost_model_json_is_the_fit_of_scaling_csv():
    tracked = json.loads((RESULTS / "cost_model.json").read_text())
    ranks = read_csv(RESULTS / "ranks.csv") if tracked.get("mpi_efficiency") is not None else None
    refit = cost_fit.fit(read_csv(RESULTS / "scaling.csv"), ranks)
    refit["speed"] = cost_fit.fit_speed(read_csv(RESULTS / "timing.csv"))  # the timing study's windows
    if "n_paper_runs" in tracked["speed"]:  # refitted on make paper's own runs
        from analysis.scenes import cases_from_config, load_config
        from lrobench.performance.paper_refit import refit as paper_refit

        configs = [BENCH / c for c in STUDIES["timing"]["paper_check"]["configs"]]
        cases = {(c.scene, c.name): c for c in cases_from_config(load_config(*configs))}
        refit["speed"]["build_cost_timing"] = refit["speed"]["build_cost"]
        refit["speed"].update(paper_refit(read_csv(RESULTS / "paper_cost_check.csv"), cases,
                                          refit["speed"]["builds_per_surface_step"], 48.0))
    tracked.pop("command")
    _close(refit, tracked, rel=1e-6)


def test_the_speed_factor_fits_every_timing_window():
    """S of every moving window (the co-moving ones, not fitted, included) within 15 % of the model."""
    speed = json.loads((RESULTS / "cost_model.json").read_text())["speed"]
    lo, hi = speed["measured_over_predicted"]
    assert 0.85 < lo <= hi < 1.15, (lo, hi)
    assert 1.0 < speed["builds_per_surface_step"] < 2.5  # a rebuild each time a grain moves ~ half the skin
    if "n_paper_runs" in speed:  # the set's own runs: fitted, and each scene predicted from the others
        assert 0.75 < speed["paper_measured_over_predicted"][0] and speed["paper_measured_over_predicted"][1] < 1.35
        assert 0.75 < speed["paper_leave_one_scene_out"][0] and speed["paper_leave_one_scene_out"][1] < 1.5
        # the minimax refit (issue 20.6): all but a few runs within the aim of +-15 %; the rest lie just
        # below the band or are seeds far from their siblings of the same case (h72_s2 costs 1.2-1.3x
        # per atom-step what s1 and s3 cost at the same size and speed: no case-level model fits both)
        if "paper_within_15pct" in speed:
            assert 0.84 < speed["paper_measured_over_predicted"][0] and speed["paper_measured_over_predicted"][1] < 1.19
            assert speed["paper_within_15pct"] >= 0.89 * speed["n_paper_runs"]


def test_cost_model_fit_is_good_on_every_run():
    model = json.loads((RESULTS / "cost_model.json").read_text())
    for row in read_csv(RESULTS / "scaling.csv"):
        if row["stage"] == "flow":
            ratio = num(row["cpu_s"]) / cost_fit.predicted_cpu_s(model, row)
            assert 0.6 < ratio < 1.6, (row["study"], row["fidelity"], row["h_d"], row["width_d"], ratio)


def test_stability_map_json_is_built_from_the_tracked_tables():
    tracked = json.loads((RESULTS / "stability_map.json").read_text())
    spec = STUDIES["stability"]
    rebuilt = stability.build_map(read_csv(RESULTS / "stability.csv"), read_csv(RESULTS / "scaling.csv"),
                                  spec.get("earlier"), SUITE_CONFIG["material"], spec.get("overlap_limit_d", 0.05))
    tracked.pop("command")
    _close(rebuilt, tracked, rel=1e-9)


def test_every_map_cell_says_where_it_comes_from():
    smap = json.loads((RESULTS / "stability_map.json").read_text())
    remeasured = {(float(r["E"]), float(r["h_d"])) for r in read_csv(RESULTS / "stability.csv")}
    for c in smap["cells"]:
        assert c["source"] in ("re-measured", "earlier", "re-measured and earlier")
        sources = {e["source"].split()[0] for e in c["evidence"]}
        assert ((c["E"], c["h_d"]) in remeasured) == ("re-measured" in sources)
        if c["largest_stable_dt_factor"] is not None:
            assert c["largest_stable_dt_factor"] < (c["smallest_unstable_dt_factor"] or math.inf)
            # no scan saw a failure at or below the largest stable factor
            assert not any(e["outcome"] == "unstable" and e["dt_factor"] <= c["largest_stable_dt_factor"]
                           for e in c["evidence"])


def test_stability_boundary_csv_is_the_boundary_of_stability_csv():
    rows = read_csv(RESULTS / "stability.csv")
    tracked = read_csv(RESULTS / "stability_boundary.csv")
    assert len(tracked) == len(stability.boundary(rows))
    for a, b in zip(stability.boundary(rows), tracked):
        assert a["E"] == num(b["E"]) and a["h_d"] == num(b["h_d"])
        for key in ("largest_stable_dt_factor", "smallest_unstable_dt_factor"):
            assert (a[key] is None and b[key] == "") or a[key] == num(b[key]), (a, b)


def test_pareto_summary_is_the_summary_of_the_runs():
    runs = read_csv(RESULTS / "pareto_runs.csv")
    tracked = read_csv(RESULTS / "pareto.csv")
    spec = STUDIES["pareto"]
    for r in runs:
        r["t_end"] = 0.0  # not kept in the per-run table
        for k in ("cpu_s", "cpu_ratio", "v_end", "dv_end", "rel_dv_mean", "rel_l2", "max_overlap_d"):
            r[k] = num(r[k])
    summary = {s["fidelity"]: s for s in pareto.summary_rows(runs, spec["reference"], spec["default"],
                                                              spec.get("tolerance", 0.02))}
    assert set(summary) == {r["fidelity"] for r in tracked} == {spec["reference"], *spec["fidelities"]}
    for t in tracked:
        s = summary[t["fidelity"]]
        for k in ("rel_dv_mean", "rel_dv_mean_se", "dv_end", "cpu_ratio", "cpu_s"):
            # the CSV keeps 6 significant digits: means of rounded values agree to ~1e-6
            assert s[k] == pytest.approx(num(t[k]), rel=1e-4, abs=1e-5), (t["fidelity"], k)
        assert str(s["within_tolerance"]) == t["within_tolerance"]
    # paired: every fidelity ran every seed of the reference, from the same packing
    seeds = {r["seed"] for r in runs if r["fidelity"] == spec["reference"]}
    for fid in spec["fidelities"]:
        assert {r["seed"] for r in runs if r["fidelity"] == fid} == seeds


def test_pareto_default_is_the_default_config_fidelity():
    """What the Pareto study justifies is what `make run` uses."""
    fast = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["fidelities"]["fast"]
    studied = SUITE_CONFIG["fidelities"][STUDIES["pareto"]["default"]]
    for key in ("E", "dt_factor", "pair_style"):
        assert float(studied[key]) == float(fast[key]) if key != "pair_style" else studied[key] == fast[key]


def test_summaries_name_the_machine_and_the_date():
    for name in ("pareto_runs.csv", "pareto.csv", "scaling.csv", "stability.csv", "restitution.csv", "timing.csv",
                 "pair_style_collisions.csv", "pair_style_layer.csv", "theory_speed.csv"):
        rows = read_csv(RESULTS / name)
        assert rows, name
        for r in rows:
            assert r["machine"].startswith(("Intel", "AMD", "ARM")) or "cores" in r["machine"], name
            assert r["date"][:4].isdigit() and "T" in r["date"], name


def test_performance_doc_is_generated_from_the_tracked_files(tmp_path):
    suite = Suite(SUITE_CONFIG)
    files = {study: [str(BENCH / p) for p in paths] for study, paths in suite.summary_inputs().items()
             if all((BENCH / p).exists() for p in paths)}
    out = tmp_path / "performance.md"
    docs.performance_doc(out, studies=dict(suite.studies), **files)
    assert out.read_text() == (ROOT / "docs" / "performance.md").read_text(), (
        "docs/performance.md differs from what bench/lrobench/docs/ makes of bench/results/: regenerate it "
        "with `.venv/bin/snakemake -s bench/Snakefile --directory bench -j1 ../docs/performance.md`")


def test_performance_doc_has_no_machine_paths_or_first_person():
    import re

    text = (ROOT / "docs" / "performance.md").read_text()
    assert not re.search(r"(^|[\s`(])/(work|tmp|home|root|usr|opt)/", text), "an absolute machine path"
    for word in (" my ", " I ", " we ", "the lead", "budget"):
        assert word not in text, word


def test_tracked_results_are_not_ignored_and_raw_runs_are():
    tracked = [f"bench/results/{p.name}" for p in RESULTS.iterdir() if not p.name.startswith(".")]
    assert tracked
    ignored = subprocess.run(["git", "check-ignore", *tracked], cwd=ROOT, capture_output=True, text=True).stdout
    assert ignored.strip() == "", f"ignored by .gitignore: {ignored}"
    raw = subprocess.run(["git", "check-ignore", "bench/raw/x.json", "bench/.snakemake/x"], cwd=ROOT,
                         capture_output=True, text=True).stdout.split()
    assert raw == ["bench/raw/x.json", "bench/.snakemake/x"]
