"""DEM-vs-theory comparisons (analysis.science.compare) on synthetic inputs with known errors."""
from __future__ import annotations

import math

import numpy as np
import pytest


import theory
from analysis.science import compare, compare_flat, compare_runout, startup, tables
from analysis.science.models import flowing_thickness
from make_fixtures import (
    D, G, NU_SETTLED, TRUE_RHEOLOGY, TRUE_SLIP, acceleration_case, deceleration_case, runout_case)

RH = TRUE_RHEOLOGY


def _attrs(h_d=24, theta=17.0, nu_settled=NU_SETTLED):
    return {"h": h_d * D, "h_d": h_d, "d": D, "theta": theta, "g": G, "case": f"h{h_d}", "scene": "acceleration",
            "nu_settled": nu_settled, "seed": 1}


def _series(v_of_t, t_end=60.0, dt=0.1):
    t = np.arange(0, t_end + dt / 2, dt)
    v = v_of_t(t)
    return {"time": t, "x_com": np.cumsum(v) * dt, "v_com": v, "ke": v**2, "stage": np.ones(t.size, int)}


def _eq11_case(scale, h_d=24, theta=17.0, n_modes=1, t_end=60.0, rh=RH):
    attrs = _attrs(h_d, theta)
    hf = flowing_thickness(attrs, rh.nu)
    com = _series(lambda t: scale * np.asarray(theory.com_velocity(t, hf, D, theta, rh, G, n_modes=n_modes)), t_end)
    return com, attrs


def test_relative_errors_and_bias():
    assert compare.relative_error([1.05, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert compare.rel_mae([1.05, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert compare.rel_mae([1.5, 1.0], [2.0, 0.0]) == pytest.approx(0.75)  # (0.5 + 1) / 2
    assert compare.bias([1.05, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert math.isnan(compare.relative_error([1.0], [0.0])) and math.isnan(compare.rel_mae([], []))


@pytest.mark.parametrize("scale", [1.05, 0.9])
def test_dem_equal_to_scaled_eq11_gives_that_error_in_every_window(scale):
    com, attrs = _eq11_case(scale)
    r = compare.com_velocity_errors(com, attrs, RH)
    for w in ("0_T", "T_3T", "3T_end"):
        assert r[f"err_eq11_{w}"] == pytest.approx(abs(scale - 1), rel=1e-9)
    assert r["bias_eq11_3T_end"] == pytest.approx(scale - 1, rel=1e-9)
    # Eq. 11 and the full series differ by a few % at most after T
    assert abs(r["err_series_3T_end"] - abs(scale - 1)) < 0.01
    hf = attrs["h"] * NU_SETTLED / RH.nu
    assert r["h_flow"] == pytest.approx(hf)
    assert r["T"] == pytest.approx(float(theory.acceleration_time(hf, D, 17.0, RH, G)))
    assert r["v_inf"] == pytest.approx(0.6 * float(theory.steady_velocity_scale(hf, D, 17.0, RH, G)))


def test_error_confined_to_the_first_window_shows_only_there():
    """A DEM series 20 % above the series for t < T and equal to it afterwards."""
    attrs = _attrs()
    hf = flowing_thickness(attrs, RH.nu)
    T = float(theory.acceleration_time(hf, D, 17.0, RH, G))
    com = _series(lambda t: np.asarray(theory.com_velocity(t, hf, D, 17.0, RH, G, n_modes=50))
                  * np.where(t < T, 1.2, 1.0))
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_series_0_T"] == pytest.approx(0.2, rel=1e-6)
    assert r["err_series_T_3T"] == 0.0 and r["err_series_3T_end"] == 0.0
    # and an error confined to [3T, end] shows only in that column
    com = _series(lambda t: np.asarray(theory.com_velocity(t, hf, D, 17.0, RH, G, n_modes=50))
                  * np.where(t >= 3 * T, 0.9, 1.0))
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_series_0_T"] == 0.0 and r["err_series_T_3T"] == 0.0
    assert r["err_series_3T_end"] == pytest.approx(0.1, rel=1e-6)


def test_windows_are_the_named_ones():
    t = np.arange(0, 10.01, 0.01)
    w = compare.window_masks(t, 2.0)
    m, note = w["0_T"]
    assert t[m].min() == 0.0 and t[m].max() < 2.0 and note == ""
    m, _ = w["T_3T"]
    assert t[m].min() == pytest.approx(2.0) and t[m].max() < 6.0
    m, _ = w["3T_end"]
    assert t[m].min() == pytest.approx(6.0) and t[m].max() == pytest.approx(10.0)


def test_run_shorter_than_3T_gives_nan_and_a_note_never_zero():
    com, attrs = _eq11_case(1.05, h_d=48, t_end=30.0)  # T ~ 18 s at 48 d
    r = compare.com_velocity_errors(com, attrs, RH, slip=TRUE_SLIP)
    assert math.isfinite(r["err_eq11_0_T"]) and math.isfinite(r["err_eq11_T_3T"])
    for k in ("eq11", "series", "slip"):
        assert math.isnan(r[f"err_{k}_3T_end"]) and math.isnan(r[f"bias_{k}_3T_end"])
    assert "[3T, end] empty" in r["note"] and "[T, 3T] cut" in r["note"]
    short = _eq11_case(1.0, t_end=2.0)
    r = compare.com_velocity_errors(*short, RH)
    assert math.isnan(r["err_eq11_T_3T"]) and "[T, 3T] empty" in r["note"]


def test_slip_model_has_its_own_T_and_zero_error_on_a_slip_series():
    com, attrs = acceleration_case(24, noise=0.0, rng=np.random.default_rng(0), rh=TRUE_SLIP, duration=60.0)
    r = compare.com_velocity_errors(com, attrs, RH, slip=TRUE_SLIP)
    for w in ("0_T", "T_3T", "3T_end"):
        assert r[f"err_slip_{w}"] < 1e-9
    hf = flowing_thickness(attrs, TRUE_SLIP.nu)
    assert r["T_slip"] == pytest.approx(float(theory.acceleration_time(hf, D, 17.0, TRUE_SLIP, G)))
    assert r["T_slip"] > r["T"]  # slip lengthens the acceleration
    assert r["v_inf_slip"] == pytest.approx(float(theory.steady_com_velocity(hf, D, 17.0, TRUE_SLIP, G)))
    assert r["err_series_3T_end"] > 0.1  # the paper's law misses the slip
    assert "no slip model" in compare.com_velocity_errors(com, attrs, RH)["note"]


def test_one_mode_fit_recovers_v_inf_and_T():
    t = np.arange(0, 40, 0.1)
    rng = np.random.default_rng(1)
    v = 2.5 * (1 - np.exp(-t / 6.0)) * (1 + 0.01 * rng.standard_normal(t.size))
    f = compare.fit_one_mode(t, v)
    assert abs(f["v_inf_fit"] - 2.5) < 3 * f["v_inf_fit_err"] + 1e-3
    assert abs(f["T_fit"] - 6.0) < 3 * f["T_fit_err"] + 1e-2
    assert math.isnan(compare.fit_one_mode(t[:2], v[:2])["T_fit"])


def test_noisy_fixture_error_is_the_noise_level():
    com, attrs = acceleration_case(24, noise=0.01, scale=1.05, rng=np.random.default_rng(0), rh=RH, duration=60.0)
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["bias_series_3T_end"] == pytest.approx(0.05, abs=0.003)
    # |1.05 (1 + e) - 1| averaged, e ~ N(0, 0.01): 0.05 to first order
    assert r["err_series_3T_end"] == pytest.approx(0.05, abs=0.004)


def test_no_flow_in_theory_is_reported_not_raised():
    com, attrs = _eq11_case(1.0)
    attrs = dict(attrs, theta=10.0)  # tan 10 deg < mu0
    r = compare.com_velocity_errors(com, attrs, RH)
    assert math.isnan(r["err_eq11_0_T"]) and "theory" in r["note"]


def test_dem_at_rest_is_flagged():
    com, attrs = _eq11_case(0.0)
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_eq11_3T_end"] == pytest.approx(1.0) and "does not flow" in r["note"]


def test_error_table_writes_csv_and_markdown(tmp_path):
    rows = compare.error_table([compare.com_velocity_errors(*_eq11_case(1.05), RH, slip=TRUE_SLIP)])
    tables.write_table(rows, tmp_path / "t.csv", tmp_path / "t.md", notes=["definition line"])
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    for col in ("err_eq11_0_T", "err_series_T_3T", "err_slip_3T_end", "T", "T_slip", "v_inf_fit", "T_fit", "seed"):
        assert col in header
    md = (tmp_path / "t.md").read_text()
    assert md.startswith("definition line") and "| scene |" in md


# ----------------------------------------------------------------------------- flat plane
def _flat_com(eps, L, v_exit=2.0):
    t = np.arange(0, 10, 0.1)
    stage = np.where(t < 6.0, 1, 2)
    x = np.where(t < 6.0, t, 6.0 - 0.1 + L * (1 - np.exp(-(t - 5.9))) / (1 - np.exp(-(t[-1] - 5.9))))
    ke = np.where(t < 6.0, eps, 0.0)
    v = np.where(t < 6.0, v_exit, 0.0)
    return {"time": t, "x_com": x, "v_com": v, "ke": ke, "stage": stage}


def test_measured_runout_from_the_series_without_switch_attributes():
    com = _flat_com(eps=3.0, L=1.5)
    m = compare_runout.measured_runout(com)
    i = compare_runout.stage_switch(com)
    assert com["stage"][i] == 1 and com["stage"][i + 1] == 2
    assert m["L_flat"] == pytest.approx(1.5) and m["switch_source"] == "series" and m["stop_source"] == "series"
    assert m["eps"] == pytest.approx(3.0) and m["v_exit"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="flat"):
        compare_runout.stage_switch({"stage": np.ones(3, int)})


def test_measured_runout_uses_the_exact_switch_and_stop_states():
    com = _flat_com(eps=3.0, L=1.5)
    attrs = {"switch_time": 5.95, "switch_x_com": 5.97, "switch_v_com": 2.1, "switch_ke": 3.3, "switch_step": 10,
             "stop_time": 9.9, "stop_x_com": 7.6, "stop_v_com": 0.0, "stop_ke": 0.0, "stop_step": 20}
    m = compare_runout.measured_runout(com, attrs)
    assert m["switch_source"] == "attributes" and m["stop_source"] == "attributes"
    assert m["L_flat"] == pytest.approx(7.6 - 5.97) and m["eps"] == 3.3 and m["v_exit"] == 2.1
    assert m["t_switch"] == 5.95 and m["v_peak"] == pytest.approx(2.1)
    # only the switch given: the stop falls back to the last sample
    m = compare_runout.measured_runout(com, {k: v for k, v in attrs.items() if k.startswith("switch")})
    assert m["stop_source"] == "series" and m["L_flat"] == pytest.approx(com["x_com"][-1] - 5.97)


def test_runout_comparison_eq19_and_eq25_with_both_factors():
    com = _flat_com(eps=3.0, L=1.5)
    attrs = {"h": 2.4, "h_d": 24, "d": D, "theta": 20.0, "g": G, "H_com": 2.0, "case": "x_s1", "scene": "runout",
             "nu_settled": NU_SETTLED, "seed": 1}
    r = compare_runout.runout_comparison(com, attrs, RH, solver=False)
    hf = 2.4 * NU_SETTLED / RH.nu
    assert r["h_flow"] == pytest.approx(hf) and r["group"] == "x"
    assert r["eq19_measured_eps"] == pytest.approx(3.0 / (RH.mu0 * G))
    assert r["ratio_dem_eq19_measured_eps"] == pytest.approx(1.5 / (3.0 / (RH.mu0 * G)))
    assert r["eq18"] == pytest.approx(float(theory.flat_distance(2.0, hf, D, 20.0, RH, G)))
    one = float(theory.max_com_velocity(2.0, 20.0, RH.mu0, G))
    plug = float(theory.max_com_velocity(2.0, 20.0, RH.mu0, G, approximation="plug"))
    assert r["v_exit_eq25_one_mode"] == pytest.approx(one) and r["v_exit_eq25_plug"] == pytest.approx(plug)
    assert plug / one == pytest.approx(math.sqrt(2) / (3 * float(theory.kappa(1)[0]) / (2 * math.sqrt(5))))
    assert r["ratio_vexit_eq25_one_mode"] == pytest.approx(2.0 / one)
    assert r["ratio_vexit_eq25_plug"] == pytest.approx(2.0 / plug)
    assert r["ratio_vpeak_eq25_plug"] == pytest.approx(2.0 / plug)
    # Eq. 18 (one mode, locking) stays below the constant-friction bound of Eq. 19
    assert r["eq18"] < r["eq19_pred_eps"]


def test_solver_runout_agrees_with_one_mode_theory():
    s = compare_runout.solver_runout(2.0, 2.4, D, 20.0, RH, G)
    assert s["t_s"] == pytest.approx(float(theory.slope_exit_time(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)
    assert s["eps"] == pytest.approx(float(theory.exit_kinetic_energy(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)
    assert s["L_flat"] == pytest.approx(float(theory.flat_distance(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)


def test_synthetic_solver_dem_matches_solver_on_h_flow():
    com, attrs, s = runout_case(1.0)
    r = compare_runout.runout_comparison(com, attrs, RH)
    assert r["dem_switch_source"] == "attributes"
    assert r["ratio_dem_solver_L_flat"] == pytest.approx(1.0, abs=0.01)
    assert r["dem_eps"] == pytest.approx(r["solver_eps"], rel=1e-6)


def test_eq16_locking():
    v_s = np.array([0.0, 1.0, 3.0])
    t = np.linspace(0, 2, 201)
    v = compare_flat.eq16_profiles(v_s, None, t, 2.4, D, RH, G)
    assert np.all(v >= 0) and np.all(np.diff(v, axis=0) <= 1e-15)
    Tb = float(theory.C_coefficient(0.0, RH)) * 2.4**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(G) * D)
    tf = float(theory.lock_delay(3.0, Tb, RH.mu0, G))
    assert v[t > tf + 0.01, 2].max() == 0.0 and v[t < tf - 0.01, 2].min() > 0.0


def test_flat_profiles_from_synthetic_exit_profile():
    """The Eq. 16 curves, started from the DEM's exit profile mapped onto h_flow, match it."""
    com, prof, attrs = deceleration_case(rh=RH)
    fp = compare_flat.flat_profiles(com, prof, attrs, RH, [0.0, 0.5, 1.0])
    assert fp["exit_time"] == pytest.approx(1.0) and fp["switch_source"] == "series"
    assert fp["h_flow"] == pytest.approx(2.4 * NU_SETTLED / RH.nu)
    for k in range(3):
        ok = np.isfinite(fp["v_dem"][k]) & (fp["y_dem"] > 0) & (fp["y_dem"] < fp["h_flow"])
        th = np.interp(fp["y_dem"][ok], fp["y_th"], fp["v_eq16"][k])
        np.testing.assert_allclose(fp["v_dem"][k][ok], th, atol=0.05)
    assert fp["v_solver"].shape[0] == 3


# ----------------------------------------------------------------------------- slip length proportional to h_flow
def test_proportional_slip_model_gets_each_case_its_slip_length():
    from analysis.science.models import SLIP_PROP, Model

    lam = 0.1
    prop = Model(SLIP_PROP, {"mu0": 0.26, "beta": 0.9, "nu": 0.8, "slip_ratio": lam}, np.zeros((4, 4)))
    const = Model("slip", {"mu0": 0.26, "beta": 0.9, "nu": 0.8, "slip_length_d": 2.0}, np.zeros((4, 4)))
    for h_d in (24, 48):
        attrs = _attrs(h_d)
        hf = flowing_thickness(attrs, 0.8)
        rh = theory.Rheology(mu0=0.26, beta=0.9, nu=0.8, slip_length_d=lam * hf / D)
        assert compare.case_rheology(prop, attrs).slip_length_d == pytest.approx(lam * hf / D)
        com = _series(lambda t: np.asarray(theory.com_velocity(t, hf, D, 17.0, rh, G, n_modes=50)), t_end=150.0)
        r = compare.com_velocity_errors(com, attrs, RH, slip=prop, extra={"slip_const": const, "slip_prop": prop})
        for w in ("0_T", "T_3T", "3T_end"):
            assert r[f"err_slip_{w}"] < 1e-9 and r[f"err_slip_prop_{w}"] < 1e-9
        assert r["err_slip_const_3T_end"] > 0.01  # one constant ell is another law
        assert r["T_slip_prop"] == pytest.approx(float(theory.acceleration_time(hf, D, 17.0, rh, G)))
        assert r["v_inf_slip_prop"] == pytest.approx(float(theory.steady_com_velocity(hf, D, 17.0, rh, G)))
        assert r["slip_length_d_slip"] == pytest.approx(lam * hf / D)
    cols = compare.error_table([r])[0]
    assert {"err_slip_prop_0_T", "err_slip_const_3T_end", "T_slip_prop", "v_inf_slip_const"} <= set(cols)
    # without extras the columns are NaN, never missing or 0
    r0 = compare.com_velocity_errors(*_eq11_case(1.0), RH)
    assert math.isnan(r0["err_slip_prop_0_T"]) and math.isnan(r0["T_slip_const"])


# ----------------------------------------------------------------------------- start-up friction
def test_initial_acceleration_and_start_friction_of_a_known_a0():
    rng = np.random.default_rng(3)
    a0, theta = 0.15, 17.0
    t = np.arange(0.0, 3.0, 0.1)
    v = a0 * t + 0.002 * rng.standard_normal(t.size)
    f = startup.initial_acceleration(t, v, 1.0)
    assert f["n_samples"] == 11 and abs(f["a0"] - a0) < 3 * f["a0_err"] and f["a0_err"] < 0.01
    th = math.radians(theta)
    assert startup.start_friction(a0, theta, G) == pytest.approx(math.tan(th) - a0 / (G * math.cos(th)))
    # a rigid layer at mu0 accelerates at g (sin - mu0 cos): mu_start = mu0
    assert startup.start_friction(G * (math.sin(th) - 0.26 * math.cos(th)), theta, G) == pytest.approx(0.26)
    assert math.isnan(startup.initial_acceleration(t, v, 0.15)["a0"])  # fewer than 3 samples
    assert startup.half_time([0, 1, 2, 3], [0, 1, 2, 3], 3.0) == pytest.approx(1.5)
    assert math.isnan(startup.half_time([0, 1], [0, 0.1], 3.0))
    assert startup.startup_delay(0.1, 0.3, 1.0) == pytest.approx(2.0)
    assert startup.startup_delay(-0.1, 0.3, 1.0) == math.inf


def _delayed_start(a0, t_w=1.0, h_d=24, theta=17.0, seed=1, t_end=100.0):
    """DEM = a plug at a0 until it reaches the model's velocity a_th t_w, then the model, t_delay later."""
    attrs = dict(_attrs(h_d, theta), seed=seed, case=f"h{h_d}_s{seed}")
    hf = flowing_thickness(attrs, RH.nu)
    t = np.arange(0.0, t_end + 0.05, 0.1)
    vth = np.asarray(theory.com_velocity(t, hf, D, theta, RH, G, n_modes=50))
    a_th = startup.initial_acceleration(t, vth, t_w)["a0"]
    t1 = t_w * a_th / a0
    t_d = t1 - t_w
    v = np.where(t <= t1, a0 * t, np.asarray(theory.com_velocity(np.maximum(t - t_d, 0), hf, D, theta, RH, G,
                                                                   n_modes=50)))
    com = {"time": t, "x_com": np.cumsum(v) * 0.1, "v_com": v, "ke": v**2, "stage": np.ones(t.size, int)}
    return com, attrs, t_d


def test_startup_friction_recovers_a0_and_a_delay_it_causes():
    win = (("1 s", 1.0, None), ("0.1 T", None, 0.1))
    rows = []
    for seed, a0 in ((1, 0.09), (2, 0.10), (3, 0.11)):
        com, attrs, t_d = _delayed_start(a0, seed=seed)
        rs = startup.startup_friction(com, attrs, RH, windows=win)
        r = rs[0]
        assert r["a0"] == pytest.approx(a0, rel=1e-9) and r["window"] == "1 s" and r["n_samples"] == 11
        assert r["mu_start"] == pytest.approx(startup.start_friction(a0, 17.0, G)) and r["mu_start"] > RH.mu0
        assert r["t_delay_paper"] == pytest.approx(t_d, rel=1e-9)
        assert r["lag_paper"] == pytest.approx(t_d, abs=0.05)  # the delayed model reaches v_inf/2 t_d later
        assert math.isnan(r["lag_slip"])  # no slip model given
        assert rs[1]["t_w"] == pytest.approx(0.1 * r["T_paper"])
        rows += rs
    table = startup.startup_table(rows)
    assert [t["window"] for t in table] == ["1 s", "0.1 T"] and table[0]["n_seeds"] == 3
    t0 = table[0]
    assert t0["a0_mean"] == pytest.approx(0.10) and t0["mu_start_per_seed"].count(" ") == 2
    assert t0["verdict_paper"].startswith("yes") and t0["explained_paper"] == pytest.approx(1.0, abs=0.15)
    notes = startup.startup_notes(table, "slip_x")
    assert "Does μ_start explain the lag of the 24 d layer over [0, T]? yes" in notes[-1]


def test_a_lag_that_builds_up_after_a_normal_start_is_not_a_start_up_friction():
    attrs = _attrs()
    hf = flowing_thickness(attrs, RH.nu)
    rows = []
    for seed, stall in ((1, 2.5), (2, 3.0), (3, 3.5)):
        a = dict(attrs, seed=seed, case=f"h24_s{seed}")
        # the model until 2 s, then a stall of `stall` seconds, then the model again
        com = _series(lambda t: np.asarray(theory.com_velocity(np.where(t < 2.0, t, np.maximum(t - stall, 2.0)),
                                                               hf, D, 17.0, RH, G, n_modes=50)), t_end=100.0)
        rows += startup.startup_friction(com, a, RH, slip=TRUE_SLIP, windows=(("1 s", 1.0, None),))
    assert all(abs(r["mu_start"] - RH.mu0) < 0.01 for r in rows)  # the model's own start: mu_start ~ mu0
    t = startup.startup_table(rows)[0]
    assert t["lag_paper_mean"] == pytest.approx(3.0, abs=0.1)
    assert t["verdict_paper"].startswith("no") and abs(t["t_delay_paper"]) < 0.05
    assert "no" in startup.startup_notes([t])[-1].split("?")[1][:4]
