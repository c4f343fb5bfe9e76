"""The "paper says -> we measure" table (analysis.science.claims): fits, verdicts, creeping layer."""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "fixtures"))

from analysis.science import claims  # noqa: E402
from make_fixtures import TRUE_RHEOLOGY, deceleration_case  # noqa: E402

H = np.array([24.0, 48.0, 72.0, 96.0])


def test_exact_power_law_gives_its_exponent():
    y = 3.0 * H**1.5
    fit = claims.power_law_exponent(H, y, 0.02 * y)
    assert fit["b"] == pytest.approx(1.5, abs=1e-12)
    # ln-space errors of 2 %: SE of the slope = 0.02 / sqrt(sum (ln h - mean)^2)
    lx = np.log(H)
    assert fit["b_se"] == pytest.approx(0.02 / math.sqrt(np.sum((lx - lx.mean()) ** 2)), rel=1e-9)
    assert claims.verdict(fit["b"], fit["b_se"], 1.5) == "consistent"


def test_other_exponent_is_told_apart():
    y = H**1.2
    fit = claims.power_law_exponent(H, y, 0.01 * y)
    assert fit["b"] == pytest.approx(1.2, abs=1e-12)
    assert claims.verdict(fit["b"], fit["b_se"], 1.5) == "differs"


def test_standard_error_covers_the_truth_at_the_stated_rate():
    """Noisy data with honest error bars: |b - 1.5| <= 2 SE in ~95 % of the draws (binomial bounds)."""
    rng = np.random.default_rng(7)
    sigma, hits, n = 0.05, 0, 400
    for _ in range(n):
        y = 2.0 * H**1.5 * np.exp(sigma * rng.standard_normal(H.size))
        fit = claims.power_law_exponent(H, y, sigma * y)
        hits += abs(fit["b"] - 1.5) <= 2 * fit["b_se"]
    assert 0.90 <= hits / n <= 0.995


def test_one_seed_is_not_resolved():
    fit = claims.power_law_exponent(H, H**1.5, [float("nan")] * 4)
    assert fit["b"] == pytest.approx(1.5) and math.isnan(fit["b_se"])
    assert claims.verdict(fit["b"], fit["b_se"], 1.5) == "not resolved"


def test_bound_verdicts():
    assert claims.verdict(0.9, 0.02, 1.0, "at_most") == "consistent"
    assert claims.verdict(1.03, 0.02, 1.0, "at_most") == "consistent"  # above, not resolved above
    assert claims.verdict(1.10, 0.02, 1.0, "at_most") == "differs"


def _fig5_rows():
    rows = []
    for h_d, eps, L in ((24, 1.0, 0.9), (96, 1.02, 3.0)):
        for seed, f in ((1, 0.99), (2, 1.01)):
            rows.append({"scene": "runout", "group": f"h{h_d}_theta23_H20", "case": f"h{h_d}_theta23_H20_s{seed}",
                         "theta": "23", "H_com": "20", "h_d": str(h_d), "dem_eps": str(eps * f * 50),
                         "dem_L_flat": str(L * f * 10), "ratio_dem_eq19_measured_eps": str(0.9 * f),
                         "ratio_vpeak_eq25_one_mode": str(0.8 * f)})
    return rows


def test_runout_claims_from_cases():
    rows = claims.runout_claims(_fig5_rows(), {}, TRUE_RHEOLOGY)
    by = {r["claim"]: r for r in rows}
    eps = by["ε_s independent of h for h > h_thr"]
    assert eps["value"] == pytest.approx(1.02, rel=1e-3) and eps["verdict"] == "consistent"
    eq19 = [r for r in rows if r["claim"].startswith("L̄_COM below")]
    assert eq19 and all(r["value"] == pytest.approx(0.9) and r["verdict"] == "consistent" for r in eq19)
    v25 = by["v_max ≤ Eq. 25"]
    assert v25["value"] == pytest.approx(0.8) and "0 resolved above 1" in v25["we_measure"]
    # L_COM = H/tan(theta) + Lbar over H/mu0, for the points thick enough
    thick = [r for r in rows if r["claim"].startswith("L_COM")]
    expect = (20 / math.tan(math.radians(23)) + 30.0) * TRUE_RHEOLOGY.mu0 / 20
    assert thick and thick[0]["value"] == pytest.approx(expect, rel=1e-9)


def _decel(tail):
    cases = []
    for seed, scale in ((1, 1.0), (2, 1.04)):
        com, prof, attrs = deceleration_case(scale=scale, seed=seed)
        if tail:  # a creeping tail: 5 % of the surface speed everywhere Eq. 16 has stopped the grains
            v = prof["vx"]
            inside = prof["solid_fraction"] > 0
            top = v.max(axis=1, keepdims=True)
            prof["vx"] = np.where(inside & (v <= 0) & (top > 0), 0.05 * top, v)
        cases.append((com, prof, attrs))
    return cases


def test_creeping_layer_absent_in_eq16_and_found_when_present():
    none = claims.creeping_layer(_decel(tail=False), TRUE_RHEOLOGY)
    assert none["n"] == 2 and none["ratio"] == pytest.approx(0.0, abs=1e-12)
    assert "not resolved above 0" in claims.creep_claim(_decel(tail=False), TRUE_RHEOLOGY)[0]["verdict"]
    found = claims.creeping_layer(_decel(tail=True), TRUE_RHEOLOGY)
    assert 0.03 < found["ratio"] <= 0.05 + 1e-12


def test_scaling_claims_read_the_figure3_table(tmp_path):
    path = tmp_path / "fig3.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["h_d", "theta", "n_seeds", "v_inf_mean", "v_inf_sem", "T_fit_mean",
                                           "T_fit_sem"])
        w.writeheader()
        for h in H:
            w.writerow({"h_d": h, "theta": 17, "n_seeds": 3, "v_inf_mean": 0.1 * h**1.5, "v_inf_sem": 0.01 * h**1.5,
                        "T_fit_mean": 0.05 * h, "T_fit_sem": 0.001 * h})
    rows = claims.scaling_claims(claims._read_csv(path))
    assert [r["claim"] for r in rows] == ["v_inf ∝ h^{3/2}", "T ∝ h^{3/2}"]
    assert rows[0]["value"] == pytest.approx(1.5) and rows[0]["verdict"] == "consistent"
    assert rows[1]["value"] == pytest.approx(1.0) and rows[1]["verdict"] == "differs"
