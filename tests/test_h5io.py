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
