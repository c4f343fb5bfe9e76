"""Width convergence (analysis.science.width_convergence) on synthetic steady flows written with the project's
own writers: a known v_inf per width (a width effect, seed offsets), the theory's profile with basal slip, and
missing or unmeasurable cases.  The expected numbers are computed here from what was written (numpy, scipy),
not by the module."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from scipy import stats

import theory
from analysis.post import h5io
from analysis.science import width_convergence as wc
from make_fixtures import D, G, TRUE_SLIP, flowing_h, settled_h, steady_case

WIDTHS = (24, 48, 96, 192)
SEEDS = (1, 2, 3)
V0 = 4.0  # m/s, the steady v_COM of the widest box
T_WINDOW = 20.0  # s, the DEM's steady window start (com.h5 steady_window_start)
T_END = 40.0
# seed offsets of v_inf (independent packings): a permutation of (-0.4, 0, +0.4) % per width, mean 0
OFFSETS = {24: (0.004, -0.004, 0.0), 48: (-0.004, 0.0, 0.004), 96: (0.0, 0.004, -0.004), 192: (-0.004, 0.004, 0.0)}


def _com(factor, seed):
    """v_COM: a ramp up to the steady value V0 factor, which it holds (no noise) from well before T_WINDOW."""
    t = np.round(np.arange(0.0, T_END + 1e-9, 0.1), 10)
    v = V0 * factor * (1.0 - np.exp(-t / 1.5))
    v[t >= T_WINDOW] = V0 * factor  # exactly steady in the window
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * 0.1)])
    return {"time": t, "x_com": x, "v_com": v, "ke": 0.5 * v**2, "stage": np.ones(t.size, int)}


def _write(root, scene, h_d, theta, width, seed, factor, profiles=True, stop_time=None):
    rng = np.random.default_rng(100 * width + seed)
    case = f"h{h_d}_w{width}_s{seed}"
    _, prof, attrs = steady_case(theta, h_d=h_d, n_snap=12, noise_v=0.0005, noise_nu=0.0005, rng=rng, rh=TRUE_SLIP,
                                 seed=seed, scene=scene, case=case, average=True, n_block=2)
    attrs.update(width_d=float(width))
    com = _com(factor, seed)
    stop = T_END - 0.1 * seed if stop_time is None else stop_time
    com_attrs = {**attrs, "steady_window_start": T_WINDOW, "stop_time": stop, "stop_condition": "steady",
                 "stop_step": 1000, "stop_x_com": float(com["x_com"][-1]), "stop_v_com": float(com["v_com"][-1]),
                 "stop_ke": float(com["ke"][-1])}
    base = root / scene / case
    h5io.write_com(base / "com.h5", **com, attrs=com_attrs)
    if profiles:
        h5io.write_profiles(base / "profiles.h5", prof["y"], prof["time"], prof["vx"] * factor,
                            prof["solid_fraction"], prof["count"], attrs, time_start=prof["time_start"],
                            time_end=prof["time_end"])
    return base


def _factor(effect, width, seed, offsets=OFFSETS, scale=1.0):
    return (1.0 + effect.get(width, 0.0)) * (1.0 + scale * offsets[width][SEEDS.index(seed)])


def _scene(root, effect, scene="width_h24", h_d=24, theta=19.0, skip=(), no_profiles=(), scale=1.0):
    for w in WIDTHS:
        for s in SEEDS:
            if (w, s) in skip:  # a failed run: no com.h5
                continue
            _write(root, scene, h_d, theta, w, s, _factor(effect, w, s, scale=scale),
                   profiles=(w, s) not in no_profiles)


def _rheology(path, nu=TRUE_SLIP.nu):
    """A rheology.json with the paper model only (its nu gives h_flow of u_b)."""
    path.write_text(json.dumps({"models": {"paper": {"parameters": ["mu0", "beta", "nu"], "mu0": TRUE_SLIP.mu0,
                                                      "beta": TRUE_SLIP.beta, "nu": nu, "cov": np.zeros((3, 3)).tolist()}}}))
    return path


def _calibration(path, h_d=24, theta=19.0, v=4.1, sem="nan", sigma=0.12):
    path.write_text("scene,group,h_d,theta,n_seeds,v_com_final_mean,v_com_final_sem,v_com_final_sigma\n"
                    f"steady,h{h_d}_theta{theta:g},{h_d},{theta:g},1,{v},{sem},{sigma}\n")
    return path


def _run(tmp_path, calibration=None):
    com, prof = wc.find_cases(tmp_path / "res")
    return wc.analyse(wc.measure_cases(com, prof, _rheology(tmp_path / "rh.json")),
                      calibration if calibration is not None else tmp_path / "absent.csv")


def _rows(res, scene="width_h24"):
    return {r["width_d"]: r for r in res["groups"] if r["scene"] == scene}


def _expected(width, effect, seeds=SEEDS, scale=1.0):
    """mean, sem, n of v_inf over the seeds written: V0 x factor (the window is exactly steady)."""
    v = np.array([V0 * _factor(effect, width, s, scale=scale) for s in seeds])
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), v.size


def _welch(a, b):
    """95 % Welch half-width of mean_a - mean_b, from (mean, sem, n) tuples (scipy's t)."""
    va, vb = a[1] ** 2, b[1] ** 2
    dof = (va + vb) ** 2 / (va**2 / (a[2] - 1) + vb**2 / (b[2] - 1))
    return float(stats.t.ppf(0.975, dof) * math.sqrt(va + vb))


EFFECT = {24: 0.05}  # +5 % at 24 d, none from 48 d on


def test_recovers_the_means_u_b_solid_fraction_and_stop_time(tmp_path):
    _scene(tmp_path / "res", EFFECT)
    res = _run(tmp_path)
    rows = _rows(res)
    assert sorted(rows) == list(WIDTHS)
    for w, r in rows.items():
        m, s, n = _expected(w, EFFECT)
        assert r["v_inf_n"] == n == 3 and r["seeds"] == "1 2 3" and r["missing_seeds"] == ""
        assert r["v_inf_mean"] == pytest.approx(m, rel=1e-9)
        assert r["v_inf_sem"] == pytest.approx(s, rel=1e-6)
        assert r["v_inf_half95"] == pytest.approx(stats.t.ppf(0.975, 2) * s, rel=1e-6)
        # the theory's slip velocity at each seed's flowing thickness, scaled like v
        ub = np.mean([_factor(EFFECT, w, k) * float(theory.basal_slip_velocity(
            flowing_h(settled_h(24, k)), D, 19.0, TRUE_SLIP, G)) for k in SEEDS])
        assert r["u_b_mean"] == pytest.approx(ub, rel=0.01)
        assert r["nu_bulk_mean"] == pytest.approx(TRUE_SLIP.nu, abs=0.002)
        assert r["t_stop_mean"] == pytest.approx(np.mean([T_END - 0.1 * k for k in SEEDS]))


def test_flags_the_resolved_width_and_picks_the_converged_one(tmp_path):
    _scene(tmp_path / "res", EFFECT)
    res = _run(tmp_path)
    rows = _rows(res)
    ref = _expected(192, EFFECT)
    r24 = rows[24]
    assert r24["v_inf_diff_pct"] == pytest.approx(5.0, abs=1e-6)
    assert r24["v_inf_diff_half95"] == pytest.approx(_welch(_expected(24, EFFECT), ref), rel=1e-6)
    assert r24["v_inf_resolved"] and r24["v_inf_verdict"] == "resolved"
    for w in (48, 96):
        r = rows[w]
        half_pct = 100 * _welch(_expected(w, EFFECT), ref) / ref[0]
        assert abs(r["v_inf_diff_pct"]) < 1e-6 and not r["v_inf_resolved"]
        assert r["v_inf_diff_half95_pct"] == pytest.approx(half_pct, rel=1e-6) and half_pct < 2.0
        assert r["v_inf_verdict"] == f"not resolved (resolution {half_pct:.2g} %)"
    assert rows[192]["v_inf_verdict"] == wc.REFERENCE and math.isnan(rows[192]["v_inf_diff"])
    assert res["scenes"]["width_h24"]["converged_width_d"] == 48
    assert res["scenes"]["width_h24"]["convergence"].startswith("converged from 48 d")


def test_a_width_effect_up_to_96_d_moves_the_converged_width(tmp_path):
    effect = {24: 0.05, 48: 0.02}
    _scene(tmp_path / "res", effect)
    res = _run(tmp_path, _calibration(tmp_path / "cal.csv", sigma=0.5 / 100 * 4.1))
    rows = _rows(res)
    assert rows[48]["v_inf_verdict"] == "resolved" and rows[96]["v_inf_verdict"].startswith("not resolved")
    s = res["scenes"]["width_h24"]
    assert s["converged_width_d"] == 96
    # 48 d against 96 d, the calibration's width against the figures': +2 %, resolved, above a 0.5 % quoted error
    assert s["systematic_48_vs_96_pct"] == pytest.approx(2.0, abs=1e-6)
    assert s["systematic_48_vs_96_half95_pct"] == pytest.approx(
        100 * _welch(_expected(48, effect), _expected(96, effect)) / _expected(96, effect)[0], rel=1e-6)
    assert s["systematic_48_vs_96_verdict"] == "resolved"
    assert s["calibration_quoted_error_pct"] == pytest.approx(0.5)
    assert s["systematic_vs_quoted_error"] == "above the quoted error"
    assert s["calibration_quoted_error_kind"].startswith("σ of the fit")


def test_no_systematic_is_below_a_larger_quoted_error_and_a_resolved_sem_is_used(tmp_path):
    _scene(tmp_path / "res", EFFECT)
    res = _run(tmp_path, _calibration(tmp_path / "cal.csv", sem=0.12, sigma=0.02))
    s = res["scenes"]["width_h24"]
    assert s["calibration_quoted_error_kind"] == "sem over seeds"
    assert s["calibration_quoted_error_pct"] == pytest.approx(100 * 0.12 / 4.1)
    assert abs(s["systematic_48_vs_96_pct"]) < 1e-6 and s["systematic_48_vs_96_verdict"].startswith("not resolved")
    assert s["systematic_vs_quoted_error"] == "below the quoted error"
    res = _run(tmp_path, _calibration(tmp_path / "cal.csv", sem="nan", sigma=0.02))  # 0.49 %: inside the interval
    assert res["scenes"]["width_h24"]["systematic_vs_quoted_error"] == "not resolved against the quoted error"


def test_seed_noise_above_the_aim_resolves_no_convergence(tmp_path):
    _scene(tmp_path / "res", EFFECT, scale=8.0)  # offsets of +-3.2 %: resolutions of ~7 %
    res = _run(tmp_path)
    rows = _rows(res)
    for w in (24, 48, 96):
        assert rows[w]["v_inf_verdict"].startswith("not resolved (resolution ")
        assert rows[w]["v_inf_diff_half95_pct"] > 2.0
    s = res["scenes"]["width_h24"]
    assert s["converged_width_d"] is None
    assert s["convergence"].startswith("the ensemble does not resolve convergence at the 2 % level")


def test_a_missing_seed_and_a_case_without_profiles(tmp_path):
    _scene(tmp_path / "res", EFFECT, skip={(96, 3)}, no_profiles={(24, 2)})
    res = _run(tmp_path)
    rows = _rows(res)
    assert rows[96]["v_inf_n"] == 2 and rows[96]["seeds"] == "1 2" and rows[96]["missing_seeds"] == "3"
    m, s, n = _expected(96, EFFECT, seeds=(1, 2))
    assert rows[96]["v_inf_mean"] == pytest.approx(m, rel=1e-9) and rows[96]["v_inf_sem"] == pytest.approx(s, rel=1e-6)
    ref = _expected(192, EFFECT)
    half_pct = 100 * _welch((m, s, n), ref) / ref[0]
    assert rows[96]["v_inf_diff_half95_pct"] == pytest.approx(half_pct, rel=1e-6)
    assert rows[96]["v_inf_verdict"] == f"not resolved (resolution {half_pct:.2g} %)"
    # the case without profiles keeps its stop time, the rest is not measured (n = 2 for v_inf, 3 for t_stop)
    assert rows[24]["v_inf_n"] == 2 and rows[24]["t_stop_n"] == 3 and "no profiles.h5" in rows[24]["notes"]
    assert rows[24]["v_inf_mean"] == pytest.approx(_expected(24, EFFECT, seeds=(1, 3))[0], rel=1e-9)
    # two seeds at 96 d still resolve 1 % against three at 192 d (Welch's dof): 48 d stays the converged width
    assert 0.9 < half_pct < 2.0 and res["scenes"]["width_h24"]["converged_width_d"] == 48


def test_cli_writes_the_four_files_for_two_scenes(tmp_path):
    _scene(tmp_path / "res", EFFECT)
    _scene(tmp_path / "res", {}, scene="width_h48", h_d=48, theta=17.0)
    out = tmp_path / "out"
    rc = wc.main([str(tmp_path / "res"), str(out), "--scenes", "width_h24", "width_h48",
                  "--rheology", str(_rheology(tmp_path / "rh.json")),
                  "--calibration", str(_calibration(tmp_path / "cal.csv"))])
    assert rc == 0
    assert {p.name for p in out.iterdir()} == set(wc.OUT_NAMES.values())
    text = (out / "width_convergence.json").read_text()
    assert "NaN" not in text
    j = json.loads(text)
    assert j["width_h24"]["converged_width_d"] == 48 and j["width_h48"]["converged_width_d"] == 24
    assert j["width_h24"]["n_seeds"] == {"24": 3, "48": 3, "96": 3, "192": 3}
    for scene in ("width_h24", "width_h48"):
        assert math.isfinite(j[scene]["systematic_48_vs_96_pct"]) and j[scene]["systematic_48_vs_96_half95_pct"] > 0
    rows = list(csv.DictReader((out / "width_convergence.csv").open()))
    assert len(rows) == 2 * len(WIDTHS) + 2  # every width, and the 48-vs-96 row of each scene
    assert {r["comparison"] for r in rows} == {"vs widest", "calibration (48 d) vs figures (96 d)"}
    md = (out / "width_convergence.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| scene"))
    assert len(header.strip("|").split("|")) <= 10
    assert "n = 3: t = 4.3" in md and "resolution 0 %" not in md
    assert "resolved" in md and "not resolved (resolution " in md
    assert (out / "width_convergence.png").stat().st_size > 10_000


def test_cli_without_results_fails(tmp_path):
    (tmp_path / "res").mkdir()
    assert wc.main([str(tmp_path / "res"), str(tmp_path / "out")]) == 1
