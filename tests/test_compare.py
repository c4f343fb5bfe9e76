"""DEM-vs-theory comparisons (analysis.science.compare) on synthetic inputs with known errors."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "fixtures"))

import theory  # noqa: E402
from analysis.science import compare  # noqa: E402
from make_fixtures import D, G, TRUE_RHEOLOGY, acceleration_case, runout_case  # noqa: E402

RH = TRUE_RHEOLOGY


def _eq11_case(scale, h_d=24, theta=17.0, n_modes=1):
    h = h_d * D
    t = np.arange(0, 40.0, 0.1)
    v = scale * np.asarray(theory.com_velocity(t, h, D, theta, RH, G, n_modes=n_modes))
    com = {"time": t, "x_com": np.cumsum(v) * 0.1, "v_com": v, "ke": v**2, "stage": np.ones(t.size, int)}
    attrs = {"h": h, "h_d": h_d, "d": D, "theta": theta, "g": G, "case": f"h{h_d}", "scene": "acceleration"}
    return com, attrs


def test_relative_error_and_bias():
    assert compare.relative_error([1.05, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert compare.bias([1.05, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert math.isnan(compare.relative_error([1.0], [0.0]))


@pytest.mark.parametrize("scale", [1.05, 0.9])
def test_dem_equal_to_scaled_eq11_gives_that_error(scale):
    com, attrs = _eq11_case(scale)
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_eq11_all"] == pytest.approx(abs(scale - 1), rel=1e-9)
    assert r["err_eq11_late"] == pytest.approx(abs(scale - 1), rel=1e-9)
    assert r["bias_eq11_late"] == pytest.approx(scale - 1, rel=1e-9)
    # Eq. 11 and the full series differ by a few % at most after t = T/2
    assert abs(r["err_full_late"] - abs(scale - 1)) < 0.02
    assert r["T"] == pytest.approx(float(theory.acceleration_time(attrs["h"], D, 17.0, RH, G)))
    assert r["v_inf"] == pytest.approx(0.6 * float(theory.steady_velocity_scale(attrs["h"], D, 17.0, RH, G)))


def test_dem_equal_to_full_series_has_zero_full_error():
    com, attrs = _eq11_case(1.0, n_modes=50)
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_full_all"] < 1e-12
    assert r["err_eq11_all"] > r["err_full_all"]


def test_noisy_fixture_error_is_the_noise_level():
    com, attrs = acceleration_case(24, noise=0.01, scale=1.05, rng=np.random.default_rng(0))
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["bias_full_late"] == pytest.approx(0.05, abs=0.003)
    assert r["err_full_late"] == pytest.approx(math.hypot(0.05, 0.01), abs=0.005)


def test_no_flow_in_theory_is_reported_not_raised():
    com, attrs = _eq11_case(1.0)
    attrs = dict(attrs, theta=10.0)  # tan 10 deg < mu0
    r = compare.com_velocity_errors(com, attrs, RH)
    assert math.isnan(r["err_eq11_all"]) and "theory" in r["note"]


def test_dem_at_rest_is_flagged():
    com, attrs = _eq11_case(0.0)
    r = compare.com_velocity_errors(com, attrs, RH)
    assert r["err_eq11_late"] == pytest.approx(1.0) and "does not flow" in r["note"]


def test_error_table_writes_csv_and_markdown(tmp_path):
    rows = compare.error_table([compare.com_velocity_errors(*_eq11_case(1.05), RH)])
    compare.write_table(rows, tmp_path / "t.csv", tmp_path / "t.md")
    assert "err_eq11_late" in (tmp_path / "t.csv").read_text().splitlines()[0]
    assert (tmp_path / "t.md").read_text().startswith("| scene |")


def _flat_com(eps, L, v_exit=2.0):
    t = np.arange(0, 10, 0.1)
    stage = np.where(t < 6.0, 1, 2)
    x = np.where(t < 6.0, t, 6.0 - 0.1 + L * (1 - np.exp(-(t - 5.9))) / (1 - np.exp(-(t[-1] - 5.9))))
    ke = np.where(t < 6.0, eps, 0.0)
    v = np.where(t < 6.0, v_exit, 0.0)
    return {"time": t, "x_com": x, "v_com": v, "ke": ke, "stage": stage}


def test_measured_runout_from_stage_switch():
    com = _flat_com(eps=3.0, L=1.5)
    m = compare.measured_runout(com)
    i = compare.stage_switch(com)
    assert com["stage"][i] == 1 and com["stage"][i + 1] == 2
    assert m["L_flat"] == pytest.approx(1.5)
    assert m["eps"] == pytest.approx(3.0) and m["v_exit"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="flat"):
        compare.stage_switch({"stage": np.ones(3, int)})


def test_runout_comparison_eq19_of_measured_eps():
    com = _flat_com(eps=3.0, L=1.5)
    attrs = {"h": 2.4, "h_d": 24, "d": D, "theta": 20.0, "g": G, "H_com": 2.0, "case": "x", "scene": "runout"}
    r = compare.runout_comparison(com, attrs, RH, solver=False)
    assert r["eq19_measured_eps"] == pytest.approx(3.0 / (RH.mu0 * G))
    assert r["ratio_dem_eq19_measured_eps"] == pytest.approx(1.5 / (3.0 / (RH.mu0 * G)))
    assert r["eq18"] == pytest.approx(float(theory.flat_distance(2.0, 2.4, D, 20.0, RH, G)))
    assert r["v_exit_eq25"] == pytest.approx(float(theory.max_com_velocity(2.0, 20.0, RH.mu0, G)))
    assert r["ratio_vexit_eq25"] == pytest.approx(2.0 / r["v_exit_eq25"])
    # Eq. 18 (one mode, locking) stays below the constant-friction bound of Eq. 19
    assert r["eq18"] < r["eq19_pred_eps"]


def test_solver_runout_agrees_with_one_mode_theory():
    s = compare.solver_runout(2.0, 2.4, D, 20.0, RH, G)
    assert s["t_s"] == pytest.approx(float(theory.slope_exit_time(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)
    assert s["eps"] == pytest.approx(float(theory.exit_kinetic_energy(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)
    assert s["L_flat"] == pytest.approx(float(theory.flat_distance(2.0, 2.4, D, 20.0, RH, G)), rel=0.1)


def test_synthetic_solver_dem_matches_solver():
    com, attrs, s = runout_case(1.0)
    r = compare.runout_comparison(com, attrs, RH)
    assert r["ratio_dem_solver_L_flat"] == pytest.approx(1.0, abs=0.01)
    assert r["dem_eps"] == pytest.approx(r["solver_eps"], rel=1e-6)


def test_eq16_locking():
    v_s = np.array([0.0, 1.0, 3.0])
    t = np.linspace(0, 2, 201)
    v = compare.eq16_profiles(v_s, None, t, 2.4, D, RH, G)
    assert np.all(v >= 0) and np.all(np.diff(v, axis=0) <= 1e-15)
    Tb = float(theory.C_coefficient(0.0, RH)) * 2.4**1.5 / (float(theory.kappa(1)[0]) ** 2 * math.sqrt(G) * D)
    tf = float(theory.lock_delay(3.0, Tb, RH.mu0, G))
    assert v[t > tf + 0.01, 2].max() == 0.0 and v[t < tf - 0.01, 2].min() > 0.0


def test_flat_profiles_from_synthetic_exit_profile():
    """A DEM that is exactly Eq. 16 from its own exit profile: the Eq. 16 curves match it."""
    h = 2.4
    y = (np.arange(-3, 24) + 0.5) * D
    inside = (y > 0) & (y < h)
    v_s = np.where(inside, 4.0 * (1 - np.clip(y / h, 0, 1) ** 1.5), 0.0)
    t = np.arange(0, 3.0, 0.25)
    v = np.vstack([compare.eq16_profiles(v_s, None, [tt - 1.0], h, D, RH, G)[0] if tt >= 1.0 else v_s for tt in t])
    prof = {"y": y, "time": t, "vx": v, "solid_fraction": np.where(inside, 0.8, 0.0)[None, :].repeat(t.size, 0)}
    com = {"time": np.arange(0, 3.0, 0.05), "x_com": np.zeros(60), "v_com": np.zeros(60), "ke": np.zeros(60),
           "stage": np.where(np.arange(0, 3.0, 0.05) < 1.02, 1, 2)}
    attrs = {"h": h, "d": D, "g": G}
    fp = compare.flat_profiles(com, prof, attrs, RH, [0.0, 0.5, 1.0])
    assert fp["exit_time"] == pytest.approx(1.0)
    for k in range(3):
        ok = np.isfinite(fp["v_dem"][k]) & (fp["y_dem"] > 0) & (fp["y_dem"] < h)
        th = np.interp(fp["y_dem"][ok], fp["y_th"], fp["v_eq16"][k])
        np.testing.assert_allclose(fp["v_dem"][k][ok], th, atol=0.05)
    assert fp["v_solver"].shape[0] == 3
