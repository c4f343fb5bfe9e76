"""The onset of flow near h_stop (analysis.science.onset): arrest probability, onset times, shifted curves."""
from __future__ import annotations


import numpy as np
import pytest


from analysis.science import onset
from analysis.science.models import as_model
from make_fixtures import TRUE_SLIP, acceleration_case


def test_clopper_pearson_interval():
    # exact binomial intervals (printed tables): 3 of 10 -> [0.0667, 0.6525]; 0 of 10 -> [0, 0.3085]
    p = onset.arrest_probability(3, 10)
    assert p["p"] == 0.3 and p["lo"] == pytest.approx(0.0667, abs=1e-4) and p["hi"] == pytest.approx(0.6525, abs=1e-4)
    z = onset.arrest_probability(0, 10)
    assert z["lo"] == 0.0 and z["hi"] == pytest.approx(0.3085, abs=1e-4)


def _delayed(seed, delay, arrest=False):
    com, attrs = acceleration_case(24, seed=seed, noise=0.002, duration=40.0, rng=np.random.default_rng(seed))
    t, v = com["time"], com["v_com"]
    if arrest:
        v = np.full_like(v, 1e-6)
    elif delay:
        v = np.interp(t - delay, t, v, left=0.0)
    return {**com, "v_com": v}, attrs


def test_late_random_starts_are_told_apart_from_a_different_acceleration():
    cases = [_delayed(1, 0.0), _delayed(2, 3.0), _delayed(3, 6.0), _delayed(4, 0.0, arrest=True)]
    (row,) = onset.onset_table(cases, as_model(TRUE_SLIP))
    assert (row["n_seeds"], row["n_arrested"]) == (4, 1) and row["p_arrest"] == 0.25
    assert row["t_on_max"] - row["t_on_min"] == pytest.approx(6.0, abs=0.15)
    assert row["shift_mean"] == pytest.approx(3.0, abs=0.15)
    # once shifted, the flowing seeds are the model's curve; unshifted they are not
    assert row["err_shifted_mean"] < 0.02 < row["err_unshifted_mean"]


def _profiles(com, attrs, nu_of_t):
    """profiles.h5-like datasets: 1 d bins over the layer, the bulk at nu_of_t(t), the top and base 2 d at 0.5."""
    d, h = attrs["d"], attrs["h"]
    y = np.arange(0.5 * d, h, d)
    t = np.arange(0.0, com["time"][-1] + 1e-9, 0.5)
    nu = np.repeat(np.asarray(nu_of_t(t), float)[:, None], y.size, axis=1)
    nu[:, (y < 2 * d) | (y > h - 2 * d)] = 0.5  # excluded layers: would pull the mean down if counted
    return {"y": y, "time": t, "solid_fraction": nu, "vx": np.zeros_like(nu)}


def test_solid_fraction_of_the_stall_from_the_bulk_bins():
    cases = [_delayed(1, 2.0), _delayed(2, 5.0), _delayed(3, 8.0), _delayed(4, 0.0, arrest=True)]
    profiles = {}
    for k, (com, a) in enumerate(cases):
        law = (lambda t: np.full(t.size, 0.81)) if k == 3 else (lambda t: 0.80 - 1e-3 * t)
        profiles[(a["scene"], a["case"])] = _profiles(com, a, law)
    (row,) = onset.onset_table(cases, as_model(TRUE_SLIP), profiles=profiles)
    assert row["n_profiles"] == 4
    assert row["nu_start_mean"] == pytest.approx((3 * 0.80 + 0.81) / 4, abs=1e-12)
    # nu falls 1e-3 per second until each onset: the mean dilation is -1e-3 times the mean onset time
    assert row["dnu_stall_mean"] == pytest.approx(-1e-3 * row["t_on_mean"], rel=1e-6)
    assert row["nu_end_arrested_mean"] == pytest.approx(0.81, abs=1e-12)
    assert np.isnan(row["nu_end_arrested_half"])  # one arrested seed: no interval
    md = onset.md_rows([row])[0]
    assert len(md) <= 10 and md["arrested: p [95 %]"].startswith("1/4: 0.25")


def test_no_profiles_leaves_the_solid_fraction_unmeasured():
    (row,) = onset.onset_table([_delayed(1, 0.0), _delayed(2, 1.0)], as_model(TRUE_SLIP))
    assert row["n_profiles"] == 0 and np.isnan(row["nu_start_mean"]) and np.isnan(row["dnu_stall_mean"])


def test_onset_figure_draws_every_seed(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    cases = [_delayed(1, 2.0), _delayed(2, 0.0, arrest=True)]
    profiles = {(a["scene"], a["case"]): _profiles(com, a, lambda t: 0.8 - 1e-3 * t) for com, a in cases}
    fig = onset.figure(cases, as_model(TRUE_SLIP), profiles)
    ax, bx, cx = fig.axes[:3]
    assert len(ax.lines) == 4 and len(bx.lines) == 2 and len(cx.lines) == 2  # 2 seeds + model + arrest level
    fig.savefig(tmp_path / "onset.png")
    assert (tmp_path / "onset.png").stat().st_size > 10_000


def _onset_files(tmp_path, case_folders=False):
    """com.h5 and profiles.h5 of three seeds (two late starts, one arrest) and a figure rheology.json; in
    case folders <tmp>/onset/h24_s<k>/ (the workflow's layout) when ``case_folders``."""
    import json

    from analysis.post import h5io
    from analysis.science.models import Model

    cases = [_delayed(1, 2.0), _delayed(2, 4.0), _delayed(3, 0.0, arrest=True)]
    com_paths, prof_paths = [], []
    for k, (com, a) in enumerate(cases):
        a = {**a, "scene": "onset"}
        if case_folders:
            folder = tmp_path / "onset" / f"h24_s{k + 1}"
            folder.mkdir(parents=True)
            c, p = folder / "com.h5", folder / "profiles.h5"
        else:
            c, p = tmp_path / f"com{k}.h5", tmp_path / f"prof{k}.h5"
        h5io.write_com(c, com["time"], com["x_com"], com["v_com"], com["ke"], com["stage"], a)
        pr = _profiles(com, a, lambda t: 0.8 - 1e-3 * t)
        h5io.write_profiles(p, pr["y"], pr["time"], pr["vx"], pr["solid_fraction"], np.ones_like(pr["vx"]), a)
        com_paths.append(c)
        prof_paths.append(p)
    slip = Model("slip", {"mu0": TRUE_SLIP.mu0, "beta": TRUE_SLIP.beta, "nu": TRUE_SLIP.nu,
                          "slip_length_d": TRUE_SLIP.slip_length_d}, np.diag([1e-6, 1e-5, 1e-6, 1e-4]))
    paper = Model("paper", {"mu0": TRUE_SLIP.mu0, "beta": TRUE_SLIP.beta, "nu": TRUE_SLIP.nu}, np.diag([1e-6, 1e-5, 1e-6]))
    rh = tmp_path / "figure_rheology.json"
    rh.write_text(json.dumps({"default_model": "paper", "figure_slip_model": "slip", "mu0": TRUE_SLIP.mu0,
                              "beta": TRUE_SLIP.beta, "nu": TRUE_SLIP.nu,
                              "models": {"paper": paper.to_json(), "slip": slip.to_json()}}))
    return com_paths, prof_paths, rh


def test_onset_command_reads_the_case_folders(tmp_path):
    """python -m analysis.science.onset ONSET_DIR ...: every case folder's com.h5 and profiles.h5."""
    _onset_files(tmp_path, case_folders=True)
    out = [tmp_path / n for n in ("onset.png", "o.csv", "o.md")]
    assert onset.main([str(tmp_path / "onset"), str(tmp_path / "figure_rheology.json")] + [str(p) for p in out]) == 0
    text = out[2].read_text()
    assert "Model: slip" in text and out[0].stat().st_size > 10_000
    with pytest.raises(SystemExit, match="no \\*/com.h5"):
        onset.main([str(tmp_path / "empty"), str(tmp_path / "figure_rheology.json")] + [str(p) for p in out])


def test_make_onset_from_files(tmp_path):
    """The rule's entry point on com.h5 and profiles.h5 files (matched by scene and case) and a rheology.json."""
    com_paths, prof_paths, rh = _onset_files(tmp_path)
    (row,) = onset.make_onset(com_paths, prof_paths, rh, tmp_path / "onset.png", tmp_path / "o.csv", tmp_path / "o.md")
    assert row["scene"] == "onset" and row["n_arrested"] == 1 and row["n_profiles"] == 3
    assert row["dnu_stall_mean"] < 0 and "Model: slip" in (tmp_path / "o.md").read_text()
    assert (tmp_path / "onset.png").stat().st_size > 10_000
