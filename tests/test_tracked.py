"""analysis.science.tracked on the tracked tables of the paper-scale run (docs/paper, copied): the claims with
their regime and exact theory, Figure 5 paired, and the slip law chosen by held-out prediction used by the
claims (make paper-docs reruns this after a run)."""
from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from analysis.science import tracked

# the step `make paper-docs` runs after a run; about a minute of CPU (every Figure 5 case's solver), so with the
# workflow tests rather than `make check`'s fast ones
pytestmark = pytest.mark.workflow
DOCS = Path(__file__).resolve().parents[1] / "docs" / "paper"


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_tracked_claims_use_the_held_out_slip_law(tmp_path):
    tables = tmp_path / "tables"
    shutil.copytree(DOCS / "tables", tables)
    shutil.copy(DOCS / "rheology.json", tmp_path / "rheology.json")
    assert tracked.main([str(tables), str(tmp_path / "rheology.json"), str(DOCS.parents[1] / "config" / "paper.yaml")]) == 0
    choice = _rows(tables / "slip_choice_tracked.csv")
    chosen = {r["law"] for r in choice if r["chosen"] == "yes"}
    assert len(chosen) == 1 and {r["direction"] for r in choice} == {"forward", "reverse"}
    (law,) = chosen
    claims = _rows(tables / "paper_claims_tracked.csv")
    assert claims and all(r["regime_here"] and r["verdict"] for r in claims)
    eq14 = [r for r in claims if r["equation"] == "Eq. 14"]
    assert eq14 and all(f"({law})" in r["theory_what"] for r in eq14), [r["theory_what"] for r in eq14]
    # the calibration file itself is not changed: its own choice stays what it was
    assert json.loads((tmp_path / "rheology.json").read_text()) == json.loads((DOCS / "rheology.json").read_text())
    assert (tables / "fig5_paired_tracked.md").read_text().count("|---") <= 10
