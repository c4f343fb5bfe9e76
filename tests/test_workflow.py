"""The tiny scene through snakemake, end to end (real LAMMPS, a few seconds)."""
import json

import h5py
import numpy as np
import pytest
import yaml

from analysis.post import h5io
from analysis.dem.decks import deck_hash
from analysis.dem.lammps_output import marker, read_log

from snake_helpers import TINY, run_snakemake

pytestmark = pytest.mark.workflow

CASE = "results/deceleration/h12"


def test_outputs_follow_the_contract(tiny_run):
    data, attrs = h5io.read(tiny_run / CASE / "com.h5")
    assert set(data) == {"time", "x_com", "v_com", "ke", "stage"}
    with h5py.File(tiny_run / CASE / "com.h5") as f:
        units = {name: f[name].attrs["units"] for name in f}
    assert units["time"] == "s" and units["x_com"] == "m" and units["v_com"] == "m/s"
    for key in ("h", "d", "theta", "H_com", "width_d", "E", "dt", "seed", "n_grains",
                "lammps_version", "deck_sha256", "h_d", "fidelity"):
        assert key in attrs, key
    assert attrs["theta"] == 24.0 and attrs["H_com"] == 0.5 and attrs["E"] == 1.31e9
    deck = (tiny_run / CASE / "in.flow.lmp").read_text()
    assert attrs["deck_sha256"] == deck_hash(deck)
    assert attrs["lammps_version"].startswith("22 Jul 2025")
    profiles, pattrs = h5io.read(tiny_run / CASE / "profiles.h5")
    assert profiles["vx"].shape == (profiles["time"].size, profiles["y"].size)
    assert profiles["solid_fraction"].shape == profiles["vx"].shape
    assert pattrs["case"] == "h12"
    # instantaneous snapshots here (they are compared with the dumps): each averaged over one instant
    assert pattrs["average"] == "snapshot"
    np.testing.assert_array_equal(profiles["time_start"], profiles["time"])
    np.testing.assert_array_equal(profiles["time_end"], profiles["time"])
    # bulk of the settled layer: area fraction of a random disk packing
    bulk = (profiles["y"] > 0.2 * attrs["h"]) & (profiles["y"] < 0.8 * attrs["h"])
    assert 0.7 < profiles["solid_fraction"][0, bulk].mean() < 0.9


def test_no_atoms_lost_and_constant_count(tiny_run):
    run = json.loads((tiny_run / CASE / "lammps" / "run.json").read_text())
    layer = json.loads((tiny_run / "results/packings/tiny/h12_w16_s1/layer.json").read_text())
    assert run["atoms"] == layer["n_flow"] + layer["n_base"]
    log = (tiny_run / CASE / "lammps" / "log.lammps").read_text()
    assert "Lost atoms" not in log and "ERROR" not in log
    assert run["max_overlap_d"] < 0.05


def test_slope_to_flat_switch_is_a_sample_at_slope_length(tiny_run):
    data, attrs = h5io.read(tiny_run / CASE / "com.h5")
    length = attrs["slope_length"]
    assert length == pytest.approx(0.5 / np.sin(np.radians(24)))
    stage = data["stage"]
    first_flat = int(np.argmax(stage == 2))
    assert first_flat > 0 and np.all(stage[:first_flat] == 1) and np.all(stage[first_flat:] == 2)
    assert np.all(np.diff(data["time"]) > 0)  # no time twice
    # the last slope sample is the exact switch state: the step at which the distance stop fired
    switch = h5io.switch_state(attrs)
    last = first_flat - 1
    assert data["time"][last] == switch["time"] and data["x_com"][last] == switch["x_com"]
    assert data["v_com"][last] == switch["v_com"] and data["ke"][last] == switch["ke"]
    end = marker(read_log(tiny_run / CASE / "lammps" / "log.lammps"), "slope_end")
    assert switch["time"] == end["time"] and switch["x_com"] == end["x_com"]  # to the last digit
    # x_com = H_com / sin(theta), overshot by at most the distance run in one halt-check interval
    assert length <= switch["x_com"] < length + switch["v_com"] * attrs["halt_check_s"]
    # and the flat series goes on from there
    assert data["time"][first_flat] > switch["time"] and data["x_com"][first_flat] > switch["x_com"]
    stop = h5io.stop_state(attrs)
    assert attrs["stop_condition"] == "at_rest" and data["time"][-1] == stop["time"]
    assert data["x_com"][-1] == stop["x_com"] and stop["step"] == marker(read_log(
        tiny_run / CASE / "lammps" / "log.lammps"), "flat_end")["step"]


def test_steady_stop_is_decided_in_lammps_over_a_window_of_acceleration_times(tiny_run):
    config = yaml.safe_load(TINY.read_text())["scenes"]["steady"]
    for theta in config["theta"]:
        case = tiny_run / f"results/steady/h12_theta{theta}"
        data, attrs = h5io.read(case / "com.h5")
        st = marker(read_log(case / "lammps" / "log.lammps"), "steady")
        assert attrs["stop_condition"] == "steady"
        assert attrs["acceleration_time_s"] > 1.0  # T of a 12 d layer, Eq. 9
        assert st["window"] >= config["steady_min_T"] * attrs["acceleration_time_s"]
        assert st["window"] == attrs["steady_window_used_s"]
        assert abs(st["slope"]) < config.get("steady_k", 2.0) * st["slope_se"]
        assert st["drift"] < config["steady_tol"] and st["v_mean"] > 0.5
        assert st["time"] == attrs["stop_time"] == data["time"][-1]
        assert st["time"] < config["duration_s"]  # stopped by the detector, not by the clock
        # the recorded window mean is that of the series over the window (block means of
        # finer samples, so to a few per cent)
        window = data["time"] > st["window_start"]
        assert data["v_com"][window].mean() == pytest.approx(st["v_mean"], rel=0.03)
        # time-averaged profiles: one per block of the final window, the last ending at the stop
        prof, pattrs = h5io.read(case / "profiles.h5")
        assert pattrs["average"] == "window"
        assert prof["time"].size == attrs["steady_blocks"]
        assert prof["time_end"][-1] == pytest.approx(st["time"], abs=1e-9)
        assert prof["time_start"][0] >= st["window_start"] - 1e-9
        assert np.all(prof["time_end"] - prof["time_start"] > 0.5 * attrs["steady_block_s"])
        assert pattrs["window_start"] == prof["time_start"][0] and pattrs["window_end"] == prof["time_end"][-1]


def test_flat_stage_dissipates_and_ends_at_rest(tiny_run):
    data, _ = h5io.read(tiny_run / CASE / "com.h5")
    flat = data["stage"] == 2
    ke = data["ke"][flat]
    assert ke[-1] < 0.05 * ke[0]
    # only dissipation acts on the flat plane: no sample gains more than 2 % of the initial energy
    assert np.all(np.diff(ke) <= 0.02 * ke[0])
    info = read_log(tiny_run / CASE / "lammps" / "log.lammps")
    config = yaml.safe_load(TINY.read_text())
    assert abs(marker(info, "flat_end")["v_com"]) < config["scenes"]["deceleration"]["v_stop"]


def test_dump_profiles_agree_with_in_situ(tiny_run):
    insitu, _ = h5io.read(tiny_run / CASE / "profiles.h5")
    dump, _ = h5io.read(tiny_run / CASE / "profiles_dump.h5")
    # the dump has one frame more than the periodic profiles: the switch step's (written at the stop,
    # between two periodic frames); the in-situ profile of that step is profiles.h5's switch_*
    extra = ~np.isin(np.round(dump["time"], 9), np.round(insitu["time"], 9))
    switch = h5io.switch_profile(insitu)
    assert extra.sum() == (0 if switch is None else 1)
    if switch is not None:
        assert dump["time"][extra][0] == pytest.approx(switch["time"], rel=1e-9)
    dump = {k: (v[~extra] if k in ("time", "vx", "solid_fraction", "count") else v) for k, v in dump.items()}
    np.testing.assert_allclose(insitu["time"], dump["time"], rtol=1e-9)
    # LAMMPS may add a last partial bin at the top: compare the bins both have
    common = np.intersect1d(np.round(insitu["y"], 9), np.round(dump["y"], 9))
    assert common.size >= dump["y"].size - 1
    i = np.searchsorted(np.round(insitu["y"], 9), common)
    j = np.searchsorted(np.round(dump["y"], 9), common)
    np.testing.assert_array_equal(insitu["count"][:, i], dump["count"][:, j])
    # same grains, same bins: equal up to the 9 digits written in the dump
    np.testing.assert_allclose(insitu["vx"][:, i], dump["vx"][:, j], atol=1e-6)
    np.testing.assert_allclose(insitu["solid_fraction"][:, i], dump["solid_fraction"][:, j], atol=1e-6)


def test_same_seed_same_result(tiny_run, tmp_path):
    run_snakemake(tmp_path, "--configfile", str(TINY), "-j2", f"{CASE}/com.h5")
    a, _ = h5io.read(tiny_run / CASE / "com.h5")
    b, _ = h5io.read(tmp_path / CASE / "com.h5")
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])


def test_one_case_by_path_runs_only_what_it_needs(tiny_run, tmp_path):
    proc = run_snakemake(tmp_path, "--configfile", str(TINY), "-n", f"{CASE}/com.h5")
    out = proc.stdout
    assert "dump_profiles" not in out and "depth_profiles" not in out
    for rule in ("initial_packing", "settle", "render_flow", "run_flow", "com_series"):
        assert rule in out
    # and nothing at all when it is up to date
    proc = run_snakemake(tiny_run, "--configfile", str(TINY), "-n", f"{CASE}/com.h5")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_failed_lammps_run_fails_its_rule_and_leaves_nothing(tmp_path, tiny_config_dict):
    config = tiny_config_dict
    config["fidelities"]["tiny"]["dt_factor"] = 400  # far beyond the collision time
    config["allow_unstable"] = True  # past the config check, so that LAMMPS itself fails
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = run_snakemake(tmp_path, "--configfile", str(path), "-j2", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "tiny/h12_w16_s1" in text  # names the packing that failed
    assert "dt_factor" in text  # and the likely cause
    assert not (tmp_path / "results/packings/tiny/h12_w16_s1/settled.restart").exists()
    assert not (tmp_path / "results/packings/tiny/h12_w16_s1/layer.json").exists()
    assert not (tmp_path / CASE / "com.h5").exists()
    leftovers = list((tmp_path / "results/packings/tiny").rglob(".*run-*"))
    assert leftovers == []


def test_steady_run_not_steady_in_time_fails_its_rule_and_leaves_nothing(tmp_path, tiny_config_dict):
    steady = tiny_config_dict["scenes"]["steady"]
    steady.update(theta=[21], duration_s=17, steady_tol=1e-6)  # two windows long; a drift no flow reaches
    tiny_config_dict["scenes"] = {"steady": steady}
    path = tmp_path / "not_steady.yaml"
    path.write_text(yaml.safe_dump(tiny_config_dict))
    proc = run_snakemake(tmp_path, "--configfile", str(path), "-j2", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "case steady/h12" in text and "not steady after" in text and "duration_s" in text
    case = tmp_path / "results/steady/h12"
    assert not (case / "lammps").exists() and not (case / "com.h5").exists()
    assert list(case.glob(".*run-*")) == []


def test_steady_duration_shorter_than_two_windows_is_refused(tmp_path, tiny_config_dict):
    tiny_config_dict["scenes"]["steady"]["duration_s"] = 12
    text = _refused(tmp_path, tiny_config_dict)
    assert "scenes.steady.duration_s" in text and "shorter than two steady windows" in text


def _refused(tmp_path, config) -> str:
    """Run snakemake on ``config``; it must fail before running anything. Returns its output."""
    path = tmp_path / "refused.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = run_snakemake(tmp_path, "--configfile", str(path), "-j2", check=False)
    assert proc.returncode != 0
    assert not (tmp_path / "results").exists()
    return proc.stdout + proc.stderr


def test_unstable_setting_is_refused_before_anything_runs(tmp_path, tiny_config_dict):
    tiny_config_dict["fidelities"]["tiny"]["dt_factor"] = 400
    text = _refused(tmp_path, tiny_config_dict)
    assert "dt_factor = 400" in text and "allow_unstable" in text


def test_bad_config_is_refused_before_anything_runs(tmp_path, tiny_config_dict):
    tiny_config_dict["scenes"]["deceleration"]["theta"] = [24, "steep"]
    text = _refused(tmp_path, tiny_config_dict)
    assert "theta" in text and "'steep' is not of type 'number'" in text


def test_lint_passes(tmp_path):
    proc = run_snakemake(tmp_path, "--configfile", str(TINY), "--lint", check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_figure_rules_run_on_the_tiny_scenes(tiny_run):
    for name in ("mu_of_I", "fig3_com_velocity", "fig4_flat_profiles", "fig5_flat_distance",
                 "fig6_runout_vs_volume", "fig7_heim_ratio_vs_volume"):
        path = tiny_run / "results" / "figures" / f"{name}.png"
        assert path.stat().st_size > 10_000, name
    rheology = json.loads((tiny_run / "results/calibration/rheology.json").read_text())
    assert {"mu0", "beta", "nu", "mu0_err", "beta_err", "nu_err"} <= set(rheology)
    assert 0 < rheology["mu0"] < np.tan(np.radians(23))  # below the gentlest steady slope


def test_report_holds_the_figures(tiny_run):
    run_snakemake(tiny_run, "--configfile", str(TINY), "--report", "report.html")
    html = (tiny_run / "report.html").read_text(errors="replace")
    assert "Figure 3" in html and "Figure 6" in html
