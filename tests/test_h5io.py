"""HDF5 writer and reader: the contract, units, atomic writes."""
import h5py
import numpy as np
import pytest

from analysis.post import h5io


def test_com_round_trip_with_units_and_attributes(tmp_path):
    path = tmp_path / "com.h5"
    t = np.linspace(0, 1, 11)
    h5io.write_com(path, t, t**2, 2 * t, t, np.r_[np.ones(6), 2 * np.ones(5)].astype(int),
                   {"h": 1.2, "theta": 20.0, "case": "h12", "H_com": None})
    data, attrs = h5io.read(path)
    assert set(data) == {"time", "x_com", "v_com", "ke", "stage"}
    np.testing.assert_array_equal(data["x_com"], t**2)
    assert attrs["case"] == "h12" and attrs["theta"] == 20.0 and attrs["H_com"] == "none"
    with h5py.File(path) as f:
        assert f["v_com"].attrs["units"] == "m/s"
        assert f["ke"].attrs["units"] == "J/kg"


def test_profiles_shape_is_checked(tmp_path):
    with pytest.raises(ValueError, match="vx has shape"):
        h5io.write_profiles(tmp_path / "p.h5", np.arange(3), np.arange(2), np.zeros((3, 2)),
                            np.zeros((2, 3)), np.zeros((2, 3)), {})
    assert not list(tmp_path.iterdir())


def test_interrupted_write_leaves_nothing(tmp_path):
    path = tmp_path / "com.h5"
    with pytest.raises(RuntimeError):
        with h5io.atomic_path(path) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def test_rewrite_replaces_previous_file(tmp_path):
    path = tmp_path / "x.h5"
    for value in (1.0, 2.0):
        h5io.write_datasets(path, {"a": np.array([value])}, {"a": "m"}, {})
    data, _ = h5io.read(path)
    assert data["a"][0] == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.h5"]


def test_switch_and_stop_states_from_attributes(tmp_path):
    path = tmp_path / "com.h5"
    t = np.linspace(0, 1, 5)
    state = {"switch_step": 100, "switch_time": 0.5, "switch_x_com": 1.25, "switch_v_com": 2.0, "switch_ke": 2.5,
             "stop_step": 200, "stop_time": 1.0, "stop_x_com": 2.0, "stop_v_com": 0.001, "stop_ke": 1e-6}
    h5io.write_com(path, t, t, t, t, np.array([1, 1, 1, 2, 2]), {"case": "h12", **state})
    assert h5io.switch_state(path) == {"step": 100, "time": 0.5, "x_com": 1.25, "v_com": 2.0, "ke": 2.5}
    _, attrs = h5io.read(path)
    assert h5io.stop_state(attrs)["x_com"] == 2.0
    slope_only = {k: v for k, v in state.items() if k.startswith("stop")}
    with pytest.raises(KeyError, match="switch"):
        h5io.switch_state(slope_only)


def test_profiles_record_their_averaging_interval(tmp_path):
    path = tmp_path / "p.h5"
    y, t = np.arange(3.0), np.array([1.0, 2.0])
    h5io.write_profiles(path, y, t, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), {"average": "window"},
                        time_start=t - 0.9, time_end=t)
    data, attrs = h5io.read(path)
    np.testing.assert_allclose(data["time_start"], [0.1, 1.1])
    assert attrs["average"] == "window"
    h5io.write_profiles(path, y, t, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), {})
    data, attrs = h5io.read(path)
    assert attrs["average"] == "snapshot"
    np.testing.assert_array_equal(data["time_start"], t)
    with h5py.File(path) as f:
        assert f["time_start"].attrs["units"].startswith("s")
