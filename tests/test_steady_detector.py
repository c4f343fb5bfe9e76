"""The steady-state stop of the decks (lammps_inputs/steady.lmp), run by LAMMPS on a
prescribed v_COM(t) (lammps_inputs/in.steady_check.lmp) and redone in numpy."""
import re
import subprocess

import numpy as np
import pytest

from analysis.dem import decks
from analysis.dem.lammps_output import marker, read_log
from analysis.dem.lammps_runtime import lmp_executable
from analysis.scenes import cases_from_config, validate_config

pytestmark = pytest.mark.lammps

# "Noise": incommensurate sines, so that numpy can sample exactly what LAMMPS sampled.
NOISE = [(0.04, 0.37, 0.3), (0.03, 1.1, 1.0), (0.025, 2.3, 2.0), (0.02, 0.83, 4.0)]


def _case(**scene):
    base = {"h_d": [12], "theta": [22], "width_d": [32], "slope_stop": "steady", "steady_min_T": 4,
            "steady_tol": 0.05, "duration_s": 30, "outputs": {"com_every_s": 0.05}}
    base.update(scene)
    config = validate_config({"fidelities": {"f": {"E": 1.31e10, "dt_factor": 40}},
                              "scenes": {"s": {"fidelity": "f", **base}}})
    return cases_from_config(config)[0]


def _v(t, v0, rate):
    """The prescribed v_COM [m/s] at times t [s] (numpy)."""
    return v0 + rate * t + sum(a * np.sin(2 * np.pi * t / p + ph) for a, p, ph in NOISE)


def _v_lammps(v0, rate):
    """The same as a LAMMPS formula of time."""
    terms = "".join(f"+{a}*sin(2*PI*time/{p}+{ph})" for a, p, ph in NOISE)
    return f"{v0}+{rate}*time{terms}"


def _windows(values, v0, rate):
    """The deck's detector in numpy: its state at every block end with a full window."""
    dt, ne, nr, nb, m = (values[k] for k in ("dt", "steady_nevery", "steady_nrepeat", "steady_block", "steady_blocks"))
    W, k, tol, v_stop = (values[k] for k in ("steady_window_s", "steady_k", "steady_tol", "v_stop"))
    tb, vb, states = [], [], []
    for K in range(1, values["slope_max_steps"] // nb + 1):
        t = (K * nb - ne * np.arange(nr)) * dt  # samples of the block ending at step K nb
        tb.append(t.mean())
        vb.append(_v(t, v0, rate).mean())
        if K < m:
            continue
        tt, vv = np.array(tb[-m:]), np.array(vb[-m:])
        slope, icpt = np.polyfit(tt, vv, 1)
        res = vv - (icpt + slope * tt)
        se = np.sqrt(res @ res / (m - 2) / np.sum((tt - tt.mean()) ** 2))
        drift = abs(slope) * W / abs(vv.mean())
        no_trend = bool(abs(slope) < k * se)
        states.append({"step": K * nb, "slope": slope, "slope_se": se, "v_mean": vv.mean(), "drift": drift,
                       "no_trend": no_trend, "steady": no_trend and drift < tol and vv.mean() > v_stop})
    return states


def _detector(values, v0, rate):
    """The first steady state of :func:`_windows`, or the last one (``steady`` False)."""
    states = _windows(values, v0, rate)
    return next((s for s in states if s["steady"]), states[-1])


def _run(tmp_path, values):
    (tmp_path / "in.steady_check.lmp").write_text(decks.render("in.steady_check.lmp", values))
    proc = subprocess.run([lmp_executable(), "-in", "in.steady_check.lmp", "-log", "log.lammps", "-echo", "none"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    return proc, read_log(tmp_path / "log.lammps")


def test_window_is_whole_blocks_of_at_least_min_T_acceleration_times():
    case = _case()
    values = decks.steady_check_values(case, "1.0")
    assert values["steady_window_s"] >= case.steady_min_T * case.acceleration_time_s
    assert values["steady_window"] == values["steady_blocks"] * values["steady_block"]
    assert values["steady_block"] == values["steady_nevery"] * values["steady_nrepeat"]
    assert values["slope_max_steps"] % values["steady_block"] == 0
    # the window grows as h^(3/2) (T of Eq. 9), so that a thick layer waits long enough
    thick = decks.steady_check_values(_case(h_d=[96], duration_s=600), "1.0")
    ratio = thick["steady_window_s"] / values["steady_window_s"]
    assert ratio == pytest.approx(8 ** 1.5, rel=0.02)


def test_flat_noisy_series_is_steady_and_matches_numpy(tmp_path):
    case = _case()
    values = decks.steady_check_values(case, _v_lammps(2.0, 0.0))
    proc, info = _run(tmp_path, values)
    assert proc.returncode == 0, proc.stdout[-2000:]
    got = marker(info, "steady")
    want = _detector(values, 2.0, 0.0)
    assert want["steady"]
    assert got["step"] == want["step"] == values["steady_window"]  # steady at the first full window
    for key in ("slope", "slope_se", "v_mean", "drift"):
        assert got[key] == pytest.approx(want[key], rel=1e-8, abs=1e-12), key
    assert got["window"] == pytest.approx(values["steady_window_s"])
    assert abs(got["slope"]) < case.steady_k * got["slope_se"] and got["drift"] < case.steady_tol
    assert got["slope_se"] > 0


def test_rising_series_is_not_steady_and_quits(tmp_path):
    case = _case(duration_s=40)
    rate = 0.01  # m/s^2: 0.5 % of v per second, 4 % drift over the 8 s window
    values = decks.steady_check_values(case, _v_lammps(2.0, rate))
    proc, info = _run(tmp_path, values)
    assert proc.returncode == 5
    assert any("not steady after" in e for e in info["errors"]), info["errors"]
    assert "LONGRUNOUT steady " not in (tmp_path / "log.lammps").read_text()
    want = _detector(values, 2.0, rate)
    assert want["steady"] is False
    # the error line reports the detector's last state, as numpy computes it
    line = next(e for e in info["errors"] if "not steady after" in e)
    slope, se = (float(x) for x in re.search(r"slope ([-0-9.e+]+) \+- ([-0-9.e+]+)", line).groups())
    assert slope == pytest.approx(want["slope"], rel=1e-3) and se == pytest.approx(want["slope_se"], rel=1e-3)
    assert slope > case.steady_k * se


def test_trend_hidden_in_the_noise_is_caught_by_the_drift_bound(tmp_path):
    """A slow rise that the standard-error test lets through (|slope| < k SE in most
    windows) still fails: its drift over the window exceeds steady_tol."""
    case = _case(duration_s=40, steady_tol=0.01)
    rate = 0.004  # m/s^2: 1.7 % of v over the 8.3 s window
    values = decks.steady_check_values(case, _v_lammps(2.0, rate))
    states = _windows(values, 2.0, rate)
    assert sum(s["no_trend"] for s in states) > len(states) / 2
    assert not any(s["steady"] for s in states)
    proc, info = _run(tmp_path, values)
    assert proc.returncode == 5 and any("not steady after" in e for e in info["errors"])


def test_a_layer_at_rest_fails_after_one_window_not_at_its_bound(tmp_path):
    """A layer that does not flow (near h_stop) never becomes steady: once a full window of block
    means of v_COM has a root mean square below v_stop, the run fails naming the cause."""
    case = _case(duration_s=40)
    v_rest = 0.2 * case.v_stop  # m/s: creeping far below the flat stage's rest threshold
    values = decks.steady_check_values(case, _v_lammps(v_rest, 0.0).replace("+0.04*", "+0.0004*")
                                       .replace("+0.03*", "+0.0003*").replace("+0.025*", "+0.00025*")
                                       .replace("+0.02*", "+0.0002*"))
    proc, info = _run(tmp_path, values)
    assert proc.returncode == 5
    line = next(e for e in info["errors"] if "at rest on the slope" in e)
    t_stop = float(re.search(r"at t = ([0-9.e+-]+) s", line).group(1))
    # at the first full window, far before the 40 s bound
    assert t_stop == pytest.approx(values["steady_window"] * values["dt"], rel=1e-6)
    assert t_stop < 0.5 * case.duration_s
    assert not any("not steady after" in e for e in info["errors"])
    rms = float(re.search(r"block means of v_COM ([0-9.e+-]+) m/s", line).group(1))
    assert rms == pytest.approx(v_rest, rel=0.05)


def test_a_slow_layer_above_v_stop_is_not_taken_for_one_at_rest(tmp_path):
    """Flowing at 3 v_stop with the noise of the other tests scaled to it: steady, not at rest."""
    case = _case()
    v_slow = 3 * case.v_stop
    scaled = _v_lammps(v_slow, 0.0)
    for a, _, _ in NOISE:
        scaled = scaled.replace(f"+{a}*", f"+{a * v_slow / 2.0}*")
    values = decks.steady_check_values(case, scaled)
    proc, info = _run(tmp_path, values)
    assert proc.returncode == 0, info["errors"]
    assert marker(info, "steady")["v_mean"] == pytest.approx(v_slow, rel=0.05)
