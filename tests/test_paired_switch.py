"""Figure 5 paired: the DEM exit profile is that of the switch step itself when profiles.h5 has it."""
from __future__ import annotations

import numpy as np
import pytest

from analysis.post import h5io
from analysis.science import paired
from make_fixtures import deceleration_case


def _with_switch_profile(prof, t_switch, factor):
    """profiles.h5 datasets with a switch profile = the snapshot nearest t_switch x factor (a state the
    periodic snapshots do not hold)."""
    i = int(np.argmin(np.abs(prof["time"] - t_switch)))
    return {**prof, "switch_time": np.float64(t_switch), "switch_vx": prof["vx"][i] * factor,
            "switch_solid_fraction": prof["solid_fraction"][i], "switch_count": prof["count"][i]}


def test_exit_profile_is_the_switch_steps_when_recorded(tmp_path):
    _, prof, attrs = deceleration_case()
    h_flow, t_switch = 2.0, 1.03
    snap = paired.dem_exit_profile(prof, attrs, t_switch, h_flow)
    assert not snap["switch_step"] and snap["time"] == 1.0  # nearest periodic snapshot
    # through the file, as the workflow reads it
    path = tmp_path / "profiles.h5"
    sw = _with_switch_profile(prof, t_switch, 0.5)
    h5io.write_profiles(path, prof["y"], prof["time"], prof["vx"], prof["solid_fraction"], prof["count"], attrs,
                        switch={"time": t_switch, "vx": sw["switch_vx"], "solid_fraction": sw["switch_solid_fraction"],
                                "count": sw["switch_count"]})
    data, _ = h5io.read(path)
    exact = paired.dem_exit_profile(data, attrs, t_switch, h_flow)
    assert exact["switch_step"] and exact["time"] == t_switch
    np.testing.assert_allclose(exact["y"], snap["y"])
    np.testing.assert_allclose(exact["v"], 0.5 * snap["v"])


def test_paired_source_names_the_switch_step():
    from make_fixtures import TRUE_RHEOLOGY

    _, prof, attrs = deceleration_case()
    meas = {"v_exit": 2.0, "eps": 3.0, "L_flat": 1.0, "t_switch": 1.03}
    old = paired.paired_from_exit(meas, attrs, TRUE_RHEOLOGY, prof=prof)
    new = paired.paired_from_exit(meas, attrs, TRUE_RHEOLOGY, prof=_with_switch_profile(prof, 1.03, 0.5))
    assert old["paired_source"].startswith("DEM profile at t_s -0.03 s (nearest snapshot)")
    assert new["paired_source"] == "DEM profile at the switch step"
    # the switch profile (half the snapshot) is the one scaled to the DEM's exit v_COM: twice the factor,
    # the same shape, the same flat-plane model
    assert new["paired_scale"] == pytest.approx(2.0 * old["paired_scale"], rel=1e-12)
    assert new["paired_solver_L_flat"] == pytest.approx(old["paired_solver_L_flat"], rel=1e-12)
