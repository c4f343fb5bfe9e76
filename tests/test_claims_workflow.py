"""Issue 17 through the workflow: every science target its claims need is in the DAG of config/paper.yaml and
of a tiny config with the same scene kinds (dry runs), and the tiny end-to-end run writes paper_claims with
the regime and the exact theory of each row filled."""
from __future__ import annotations

import copy
import csv
import math
import re

import pytest
import yaml

from analysis.science.verdicts import VERDICTS
from snake_helpers import ROOT, TINY, run_snakemake

pytestmark = pytest.mark.workflow

# what issue 17 reads: the claims, the held-out slip law, the onset near h_stop, the early-time collapse,
# Figure 4 to rest with its creeping layer, Figure 5 paired
ISSUE17 = ("results/tables/paper_claims.csv", "results/tables/paper_claims.md", "results/calibration/figure_rheology.json",
           "results/tables/slip_choice.md", "results/figures/fig3_onset.png", "results/tables/fig3_onset.md",
           "results/tables/fig3_early.md", "results/tables/fig4_creep.md", "results/tables/fig4_ensemble.md",
           "results/figures/fig5_flat_distance.png", "results/tables/fig5_ensemble.md")


def _planned_outputs(workdir, configfile) -> set[str]:
    proc = run_snakemake(workdir, "--configfile", str(configfile), "-n")
    out = set()
    for line in proc.stdout.splitlines():
        if m := re.match(r"^\s+output: (.*)$", line):
            out |= {p.strip() for p in m.group(1).split(",")}
    return out


def test_paper_config_plans_every_target_of_issue_17(tmp_path):
    planned = _planned_outputs(tmp_path, ROOT / "config" / "paper.yaml")
    assert set(ISSUE17) <= planned, sorted(set(ISSUE17) - planned)
    # the cases the claims need: the onset ensemble, the 25 deg slope, 96 d from H_COM = 20 m, exit profiles
    assert {f"results/onset/h24_s{s}/profiles.h5" for s in range(1, 11)} <= planned
    assert "results/runout_H20/h96_theta25_s1/profiles.h5" in planned
    assert "results/runout/h24_theta25_H20_s5/profiles.h5" in planned
    assert "results/acceleration/h96_s1/profiles.h5" in planned  # the plateaus' slip velocity u_b


def _tiny_with_every_kind() -> dict:
    c = yaml.safe_load(TINY.read_text())
    s = c["scenes"]
    s["acceleration"]["h_d"] = [12, 18]
    s["onset"] = {**copy.deepcopy(s["acceleration"]), "h_d": [12], "seed": [1, 2]}
    s["onset"]["outputs"] = {"com_every_s": 0.05, "profiles_every_s": 0.5}
    s["runout"] = {k: copy.deepcopy(v) for k, v in s["deceleration"].items()}
    s["runout"]["outputs"] = {"com_every_s": 0.02, "profiles_every_s": 0.1}
    return c


def test_tiny_config_with_every_scene_kind_plans_every_target_of_issue_17(tmp_path):
    path = tmp_path / "tiny17.yaml"
    path.write_text(yaml.safe_dump(_tiny_with_every_kind()))
    planned = _planned_outputs(tmp_path, path)
    assert set(ISSUE17) <= planned, sorted(set(ISSUE17) - planned)
    # without an onset scene there is no onset figure (nothing is planned that no output asks for)
    assert "results/figures/fig3_onset.png" not in _planned_outputs(tmp_path, TINY)


def test_tiny_run_writes_claims_with_the_regime_and_the_exact_theory(tiny_run):
    with (tiny_run / "results/tables/paper_claims.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows, "no claims row"
    assert all(r["regime_needed"] and r["regime_here"] for r in rows)
    assert all(r["verdict"] in VERDICTS for r in rows), {r["verdict"] for r in rows}
    theory = [float(r["theory"]) for r in rows if r["theory"] not in ("", "nan")]
    assert theory and all(math.isfinite(t) for t in theory)
    eq = {r["equation"] for r in rows if r["theory"] not in ("", "nan")}
    assert {"Eq. 19 (Fig. 5)", "Eq. 25"} <= eq, eq
    md = (tiny_run / "results/tables/paper_claims.md").read_text()
    assert max(line.count("|") for line in md.splitlines() if line.startswith("|")) - 1 <= 10
    assert (tiny_run / "results/calibration/figure_rheology.json").exists()
