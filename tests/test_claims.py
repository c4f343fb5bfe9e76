"""The claims table (analysis.science.claims, claims_runout, verdicts): fits, t intervals, verdicts
against the exact theory of the same case, the creeping layer."""
from __future__ import annotations

import math

import numpy as np
import pytest


import theory
from analysis.science import claims, claims_runout, compare_runout, exact, verdicts
from analysis.science.models import as_model
from make_fixtures import TRUE_RHEOLOGY, deceleration_case

H = np.array([24.0, 48.0, 72.0, 96.0])
T_975_DOF2 = 4.3027  # two-sided 95 % Student-t, 2 degrees of freedom (printed tables)


def test_exact_power_law_gives_its_exponent_and_a_t_interval():
    y = 3.0 * H**1.5
    fit = claims.power_law_exponent(H, y, 0.02 * y)
    assert fit["b"] == pytest.approx(1.5, abs=1e-12) and fit["dof"] == 2
    # ln-space errors of 2 %: SE of the slope = 0.02 / sqrt(sum (ln h - mean)^2), chi2 = 0
    lx = np.log(H)
    se = 0.02 / math.sqrt(np.sum((lx - lx.mean()) ** 2))
    assert fit["b_se"] == pytest.approx(se, rel=1e-9)
    assert fit["half"] == pytest.approx(T_975_DOF2 * se, rel=1e-4)


def test_power_law_interval_covers_the_truth_at_least_at_its_rate():
    """Noisy data with honest error bars: |b - 1.5| <= half in >= ~95 % of the draws (the χ² widening
    only ever widens it)."""
    rng = np.random.default_rng(7)
    sigma, hits, n = 0.05, 0, 400
    for _ in range(n):
        y = 2.0 * H**1.5 * np.exp(sigma * rng.standard_normal(H.size))
        fit = claims.power_law_exponent(H, y, sigma * y)
        hits += abs(fit["b"] - 1.5) <= fit["half"]
    assert 0.93 <= hits / n <= 1.0


def test_two_term_fit_recovers_the_slip_length():
    h = H * 0.1
    a, ell = 2.0, 0.35  # v = a h^1.5 + b h^0.5 with b = (5/2) a ell
    v = a * h**1.5 + 2.5 * a * ell * h**0.5
    f = claims.two_term_fit(h, v, 0.01 * v)
    assert f["a"] == pytest.approx(a, rel=1e-9) and f["ell"] == pytest.approx(ell, rel=1e-9)
    assert f["chi2"] == pytest.approx(0.0, abs=1e-12) and f["dof"] == 2
    c2, dof = claims.pure_bagnold_chi2(h, v, 0.01 * v)
    assert dof == 3 and c2 > 100  # the no-slip form cannot carry the h^1/2 term


def test_the_theory_of_slip_is_the_two_term_form():
    """The series' steady v_COM with a constant slip length is a h^{3/2} + b h^{1/2} with ell = (2/5) b/a."""
    rh = theory.Rheology(mu0=0.26, beta=0.9, nu=0.8, slip_length_d=3.0)
    h = H * 0.1
    v = np.array([float(theory.steady_com_velocity(x, 0.1, 17.0, rh)) for x in h])
    f = claims.two_term_fit(h, v, 1e-3 * v)
    assert f["ell"] / 0.1 == pytest.approx(3.0, rel=1e-6)


def test_verdict_branches():
    V = verdicts
    # resolved from the exact theory
    assert V.verdict(1.2, 0.05, 1.0, 0.0)[0] == V.DIFFERS
    # consistent, in the regime
    assert V.verdict(1.02, 0.05, 1.0, 0.01, limit=1.0, in_regime=True)[0] == V.CONSISTENT
    # outside the regime, theory 1.25 and DEM 1.22 +- 0.05 both away from the limit 1
    assert V.verdict(1.22, 0.05, 1.25, 0.005, limit=1.0, in_regime=False)[0] == V.LIMIT_NOT_REACHED
    # the DEM interval holds theory and limit
    assert V.verdict(1.15, 0.2, 1.25, 0.005, limit=1.0, in_regime=False)[0] == V.NOT_RESOLVED
    # the theory at the limit within its band: consistent even outside the stated regime
    assert V.verdict(1.0, 0.05, 1.01, 0.01, limit=1.0, in_regime=False)[0] == V.CONSISTENT
    # the theory's band widens the resolution: 1.96 * 0.1 = 0.196 > 0.15
    assert V.verdict(1.15, 0.01, 1.0, 0.1)[0] == V.CONSISTENT
    # no interval: never consistent
    assert V.verdict(1.0, float("nan"), 1.0, 0.0)[0] == V.NOT_RESOLVED
    rejected, text = V.fit_verdict(4.99 * 2, 2)
    assert rejected and "p = 0.0068" in text
    assert not V.fit_verdict(1.0 * 2, 2)[0]


def _fig3(v_of_h, T_of_h, sem_rel=0.01, T_theory=None):
    rows = []
    for h in H:
        v, T = v_of_h(h), T_of_h(h)
        rows.append({"h_d": str(h), "h_flow": str(0.1 * h), "d": "0.1", "theta": "17", "n_seeds": "3",
                     "v_inf_mean": str(v), "v_inf_sem": str(sem_rel * v), "T_fit_mean": str(T),
                     "T_fit_sem": str(sem_rel * T), "v_inf_slip": str(0.5 * (0.1 * h) ** 1.5),
                     "T_fit_slip": str((T_theory or T_of_h)(h))})
    return rows


def test_scaling_rows_compare_with_the_exact_theory_and_reject_bad_power_laws():
    rows = claims.scaling_claims(_fig3(lambda h: 0.5 * (0.1 * h) ** 1.5, lambda h: 0.02 * h**1.5), "slip", (3.0, 0.3))
    by = {r["claim"]: r for r in rows}
    v = by["v∞ ∝ h^{3/2}"]
    assert v["dem"] == pytest.approx(1.5) and v["theory"] == pytest.approx(1.5) and v["verdict"] == verdicts.CONSISTENT
    T = by["T ∝ h^{3/2}"]
    assert T["verdict"] == verdicts.CONSISTENT and T["dem_half"] > 0
    assert by["v∞ − u_b ∝ h^{3/2} (shear part)"]["verdict"] == verdicts.NOT_RESOLVED  # u_b not measured
    # T scattered far beyond its error bars: the power law is rejected, never "consistent"
    bad = claims.scaling_claims(_fig3(lambda h: 0.5 * (0.1 * h) ** 1.5,
                                      lambda h: 0.02 * h**1.5 * (1.3 if h == 48 else 1.0)), "slip")
    Tb = {r["claim"]: r for r in bad}["T ∝ h^{3/2}"]
    assert Tb["verdict"] == verdicts.DIFFERS and "rejected" in Tb["detail"]
    # a two-term v∞ (constant slip length 3 d) against the calibrated constant length
    two = claims.scaling_claims(_fig3(lambda h: (0.1 * h) ** 1.5 + 2.5 * 0.3 * (0.1 * h) ** 0.5,
                                      lambda h: 0.02 * h**1.5), "slip", (3.0, 0.3))
    t = {r["claim"][:5]: r for r in two}["v∞ = "]
    assert t["dem"] == pytest.approx(3.0, rel=1e-6) and t["verdict"] == verdicts.CONSISTENT
    shifted = claims.scaling_claims(_fig3(lambda h: (0.1 * h) ** 1.5 + 2.5 * 0.3 * (0.1 * h) ** 0.5,
                                          lambda h: 0.02 * h**1.5), "slip", (1.0, 0.1))
    assert {r["claim"][:5]: r for r in shifted}["v∞ = "]["verdict"] == verdicts.DIFFERS


def test_series_exit_agrees_with_the_independent_solver():
    """The exact slope theory (full series, integrated COM) against solve_slope (finite volumes)."""
    for H_com, h, th in ((0.5, 9.7, 23.0), (4.0, 2.4, 21.0)):
        s = compare_runout.solver_runout(H_com, h, 0.1, th, TRUE_RHEOLOGY)
        e = exact.series_exit(H_com, h, 0.1, th, TRUE_RHEOLOGY)
        assert e["t_s"] == pytest.approx(s["t_s"], rel=1e-3)
        assert e["v_exit"] == pytest.approx(s["v_exit"], rel=1e-3)
        assert e["eps"] == pytest.approx(s["eps"], rel=2e-3)


def _fig5_rows(noise=0.005):
    """Two thicknesses at 23 deg from H_COM = 0.5 m, 3 seeds, DEM = the solver (paper's law) x (1 + noise)."""
    rng = np.random.default_rng(3)
    rows = []
    for h_d in (24, 96):
        h = 0.1 * h_d
        s = compare_runout.solver_runout(0.5, h, 0.1, 23.0, TRUE_RHEOLOGY)
        v25 = float(theory.max_com_velocity(0.5, 23.0, TRUE_RHEOLOGY.mu0))
        for seed in (1, 2, 3):
            f = 1 + noise * rng.standard_normal()
            rows.append({"scene": "runout", "group": f"h{h_d}_theta23_H0.5", "case": f"h{h_d}_s{seed}", "theta": "23",
                         "H_com": "0.5", "h_d": str(h_d), "h_flow": str(h), "d": "0.1", "g": "9.81",
                         "dem_eps": str(s["eps"] * f), "dem_L_flat": str(s["L_flat"] * f),
                         "dem_v_exit": str(s["v_exit"]), "dem_v_peak": str(s["v_exit"] * f),
                         "dem_t_switch": str(s["t_s"]), "solver_eps": str(s["eps"]), "solver_L_flat": str(s["L_flat"]),
                         "eq19_pred_eps": str(s["eps"] / (TRUE_RHEOLOGY.mu0 * 9.81)), "eq18": str(s["L_flat"]),
                         "eq18_sd": "0", "ratio_dem_eq19_measured_eps": str(s["L_flat"] * TRUE_RHEOLOGY.mu0 * 9.81
                                                                            / s["eps"]),
                         "ratio_vpeak_eq25_one_mode": str(s["v_exit"] * f / v25)})
    return rows


def test_runout_rows_against_the_exact_theory_of_the_same_cases():
    models = {"paper": as_model(TRUE_RHEOLOGY), "slope": as_model(TRUE_RHEOLOGY), "form": None}
    rows = claims_runout.runout_claims(_fig5_rows(), models)
    eq14 = [r for r in rows if r["equation"] == "Eq. 14"]
    assert len(eq14) == 1
    r = eq14[0]
    # the thin layer is outside t_s << T, the theory's ratio is away from 1, the DEM (= the solver) agrees
    assert not r["in_regime"] and r["theory"] > 1.05
    assert r["dem"] == pytest.approx(r["theory"], rel=0.02)
    assert r["verdict"] == verdicts.LIMIT_NOT_REACHED
    eq25 = {r["regime_here"].split(":")[0]: r for r in rows if r["claim"].startswith("v_COM at the foot")}
    thick = eq25["runout h96_theta23_H0.5"]
    assert thick["in_regime"] and thick["theory"] == pytest.approx(thick["dem"], rel=0.02)
    # the full series at t_s << T is above the one-mode Eq. 25, towards the plug limit sqrt 2 / 1.252
    assert 1.0 < thick["theory"] < claims_runout.PLUG_OVER_ONE_MODE
    eq20 = [r for r in rows if r["equation"] == "Eq. 20"]
    assert eq20 and all(r["verdict"] == verdicts.CONSISTENT for r in eq20)
    assert all(r["verdict"] in verdicts.VERDICTS for r in rows)


def test_a_pair_with_one_seed_is_not_resolved():
    rows = [r for r in _fig5_rows() if r["case"].endswith(("_s1",))]
    models = {"paper": as_model(TRUE_RHEOLOGY), "slope": as_model(TRUE_RHEOLOGY), "form": None}
    eq14 = [r for r in claims_runout.runout_claims(rows, models) if r["equation"] == "Eq. 14"][0]
    assert eq14["verdict"] == verdicts.NOT_RESOLVED and math.isnan(eq14["dem_half"])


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
    assert claims.creep_claim(_decel(tail=False), TRUE_RHEOLOGY)[0]["verdict"] != verdicts.DIFFERS
    found = claims.creeping_layer(_decel(tail=True), TRUE_RHEOLOGY)
    assert 0.03 < found["ratio"] <= 0.05 + 1e-12
