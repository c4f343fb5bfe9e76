"""Fidelity comparisons (analysis.science.fidelity, slide_fidelity): pairing by seed across time steps,
the sign, the Student-t interval, the verdicts, the tables and the empty case."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from analysis.science import fidelity, slide_fidelity
from analysis.science import spreading as sp

T_2 = 4.303  # t_{0.975, 2}: three pairs


def _slide(scene, dt, seed, H_d=24.0, theta=30.0, ratio=0.25, **values):
    row = {"scene": scene, "dt": dt, "seed": seed, "H_d": H_d, "theta": theta, "thickness_ratio": ratio}
    row.update({q: 1.0 for q in slide_fidelity.QUANTITIES})
    row.update(values)
    return row


def _three_pairs(coarse=(40.0, 42.0, 41.0), fine=(38.0, 39.5, 39.0)):
    rows = []
    for seed, (c, f) in enumerate(zip(coarse, fine), start=1):
        rows.append(_slide("volume", 4e-5, seed, L_d=c))
        rows.append(_slide("volume_exact", 1e-6, seed, L_d=f))
    return rows


def test_slides_pair_the_same_case_across_time_steps_fine_minus_coarse():
    (c,) = slide_fidelity.fidelity_comparison(_three_pairs())
    assert (c["fine"], c["coarse"], c["n_pairs"]) == ("volume_exact", "volume", 3)
    assert (c["dt_fine"], c["dt_coarse"]) == (1e-6, 4e-5)
    assert (c["H_d"], c["theta"], c["thickness_ratio"]) == (24.0, 30.0, 0.25)
    diffs = [-2.0, -2.5, -2.0]  # fine minus coarse
    assert c["L_d_diff"] == pytest.approx(np.mean(diffs))
    assert c["L_d_diff_ci"] == pytest.approx(T_2 * np.std(diffs, ddof=1) / math.sqrt(3), rel=1e-3)
    assert c["L_d_n"] == 3 and c["L_d_coarse_mean"] == pytest.approx(41.0)
    assert c["L_d_diff_rel_pct"] == pytest.approx(100 * np.mean(diffs) / 41.0)
    assert c["L_d_diff_rel_pct_ci"] == pytest.approx(100 * c["L_d_diff_ci"] / 41.0)
    # every quantity of the summary is compared
    for q in ("L_com_d", "R_f_d", "toe_d", "heim_ratio", "alpha_fit_deg", "alpha_bed_deg", "stop_time",
              "max_overlap_d_measured"):
        assert c[f"{q}_diff"] == 0.0 and c[f"{q}_n"] == 3


def test_only_the_same_key_and_seed_at_different_time_steps_are_paired():
    rows = _three_pairs()
    rows += [_slide("other_seed", 1e-6, 4), _slide("volume", 4e-5, 5)]  # seeds 4 and 5: nothing to pair with
    rows += [_slide("same_dt", 4e-5, 1)]  # same time step as `volume`: not a fidelity pair
    rows += [_slide("steeper", 1e-6, 1, theta=35.0)]  # another key
    rows += [_slide("thicker", 1e-6, 1, ratio=0.5)]
    pair_sets = slide_fidelity.fidelity_comparison(rows)
    assert [(c["fine"], c["coarse"], c["n_pairs"]) for c in pair_sets] == [
        ("volume_exact", "same_dt", 1), ("volume_exact", "volume", 3)]


def test_a_nan_drops_its_pair_from_that_quantity_only():
    rows = _three_pairs()
    rows[1]["alpha_fit_deg"] = float("nan")  # seed 1, fine
    (c,) = slide_fidelity.fidelity_comparison(rows)
    assert c["alpha_fit_deg_n"] == 2 and c["L_d_n"] == 3


def test_verdicts_never_say_zero():
    assert fidelity.verdict(-2.2, 0.7, 3) == "resolved"
    assert fidelity.verdict(0.3, 0.7, 3) == "not resolved (resolution 0.7)"
    assert fidelity.verdict(0.0, 0.0, 3) == "not resolved (the same value in every pair)"
    assert fidelity.verdict(0.5, float("nan"), 1) == "not resolved (one pair: no interval)"
    assert fidelity.verdict(float("nan"), float("nan"), 0) == "not resolved (no pair with both values)"


def test_the_slide_table_has_a_row_per_quantity_and_its_notes(tmp_path):
    csv_path, md_path = tmp_path / "fidelity.csv", tmp_path / "fidelity.md"
    pair_sets = slide_fidelity.write(_three_pairs(), csv_path, md_path)
    assert len(pair_sets) == 1
    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    assert [r["quantity"] for r in rows] == list(slide_fidelity.QUANTITIES)
    L = rows[list(slide_fidelity.QUANTITIES).index("L_d")]
    assert float(L["t"]) == pytest.approx(T_2, abs=1e-3) and L["n"] == "3" and L["verdict"] == "resolved"
    assert rows[0]["verdict"] == "not resolved (the same value in every pair)"
    md = md_path.read_text()
    assert "95 % Student-t interval" in md and "n − 1 degrees of freedom" in md and "4.30" in md
    table = [line for line in md.splitlines() if line.startswith("| ")]
    assert len(table[0].split(" | ")) <= 10
    assert "θ = 30°, H = 24 d, h/H = 0.25" in table[1] and "volume_exact − volume" in table[1]
    (line,) = slide_fidelity.summary_lines(pair_sets)
    assert line.startswith("- Fidelity, θ = 30°, H = 24 d") and "3 pairs" in line and "runout L [d] -2.17 ± " in line


def test_without_pairs_the_tables_hold_a_header_and_no_pairs(tmp_path):
    csv_path, md_path = tmp_path / "fidelity.csv", tmp_path / "fidelity.md"
    rows = [_slide("volume", 4e-5, s) for s in (1, 2, 3)]
    assert slide_fidelity.write(rows, csv_path, md_path) == []
    lines = csv_path.read_text().splitlines()
    assert len(lines) == 1 and lines[0].startswith("H_d,theta,thickness_ratio,fine,coarse,n_pairs")
    md = md_path.read_text()
    assert "no pairs: no case of this config was run at two time steps." in md
    assert "| pair set | scenes (fine − coarse) |" in md and "| no pairs |" in md
    assert slide_fidelity.summary_lines([]) == []


def test_the_collapse_uses_the_same_pairing_and_writes_its_table(tmp_path):
    rows = []
    for seed, (coarse, fine) in enumerate([(8.0, 7.5), (9.0, 8.4), (8.5, 8.1)], start=1):
        for scene, dt, r in (("column", 2e-4, coarse), ("column_exact", 5e-6, fine)):
            rows.append({"scene": scene, "L_i_d": 20.0, "aspect": 1.0, "seed": seed, "dt": dt, "runout_norm": r})
    (c,) = sp.fidelity_comparison(rows)
    assert c["runout_norm_diff"] == pytest.approx(-0.5) and c["height_norm_n"] == 0
    fidelity.write_fidelity([c], sp.FIDELITY_KEYS, sp.FIDELITY_QUANTITIES, lambda r: f"a = {r['aspect']:g}",
                            tmp_path / "f.csv", tmp_path / "f.md", "Column collapse: fidelity")
    md = (tmp_path / "f.md").read_text()
    assert "| a = 1 | column_exact − column | 3 |" in md and "not resolved (no pair with both values)" in md
