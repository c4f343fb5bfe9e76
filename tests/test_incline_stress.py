"""Stress profiles of a steady incline flow (analysis.science.calibration.incline_stress): the deck it runs
and its reduction, on synthetic LAMMPS output of a layer whose stresses are its weight (no DEM run)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from analysis.dem import decks
from analysis.science.calibration import incline_stress as ist

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "tiny.yaml"
Y_SURFACE, H, NU, RHO_P, G = 1.2, 1.15, 0.8, 2500.0, 9.81


@pytest.fixture(scope="module")
def case():
    return ist._case(CONFIG, "steady", "h12_theta21")


def test_refuses_a_case_without_a_steady_window():
    with pytest.raises(ValueError, match="slope_stop: steady"):
        ist._case(CONFIG, "acceleration", "h12")


def test_deck_includes_the_stress_partial_once_after_the_profile_fix(case, tmp_path):
    (tmp_path / "layer.json").write_text(json.dumps({"y_surface": Y_SURFACE}))
    deck = ist.stress_deck(case, tmp_path / "layer.json")
    lines = deck.splitlines()
    fix = [i for i, line in enumerate(lines) if "profiles.txt format" in line]
    stress = [i for i, line in enumerate(lines) if line.startswith("fix             stress_profiles")]
    assert len(fix) == 1 and len(stress) == 1 and stress[0] > fix[0]
    v = decks.flow_values(case, Y_SURFACE)
    # the same blocks as the profiles: nevery nrepeat nfreq of the profile fix
    assert f"ave/chunk {v['profile_nevery']} {v['profile_nrepeat']} {v['profile_every']} bins" in lines[stress[0]]
    assert "norm none" in lines[stress[0] + 2]


def _write_run(case, run_dir: Path, tau_sign=1.0):
    """profiles.txt, stress.txt, com.txt, log.lammps, layer.json of a layer in steady flow whose
    per-atom stresses sum, per bin, to the weight of the grains above (sigma_yy = N, tau = N tan(theta))."""
    v = decks.flow_values(case, Y_SURFACE)
    block, dy = v["steady_block"], v["bin_height"]
    nb = case.steady_blocks + 2
    stop = nb * block
    z = (np.arange(20) + 0.5) * dy
    inside = z < Y_SURFACE
    depth = Y_SURFACE - z
    nu = np.where(inside, NU, 0.0)
    vx = np.where(inside, 3.0 * (1 - np.clip(depth / H, 0, 1) ** 1.5) + 0.2, 0.0)
    th = math.radians(case.theta)
    # the weight above each bin centre: whole bins above + half of the own bin
    m = nu * RHO_P * dy
    above = np.cumsum(m[::-1])[::-1] - 0.5 * m
    N = G * math.cos(th) * above
    area = case.width_d * case.material["d"] * dy
    count = np.where(inside, 30.0, 0.0)
    with open(run_dir / "profiles.txt", "w") as p, open(run_dir / "stress.txt", "w") as s:
        p.write("# x\n# x\n# Chunk Coord1 Ncount mass v_mvx density/mass\n")
        s.write("# x\n# x\n# Chunk Coord1 Ncount c_a[1] c_a[2] c_a[4] c_k[1] c_k[2] c_k[4]\n")
        for b in range(1, nb + 1):
            p.write(f"{b * block} {z.size} 600\n")
            s.write(f"{b * block} {z.size} 600\n")
            for i in range(z.size):
                mass = 20.0 if inside[i] else 0.0
                p.write(f"{i + 1} {z[i]:.6g} {count[i]:g} {mass:g} {mass * vx[i]:.10g} {nu[i] * RHO_P:.10g}\n")
                sig = N[i] * area
                s.write(f"{i + 1} {z[i]:.6g} {count[i]:g} {-sig:.10g} {-sig:.10g} "
                        f"{tau_sign * sig * math.tan(th):.10g} -1e-3 {-0.004 * sig:.10g} 0\n")
    dt = v["dt"]
    t = np.arange(0, stop + 1, block // 4) * dt
    np.savetxt(run_dir / "com.txt", np.column_stack([t / dt, t, 2.0 * t, np.full(t.size, 2.0), t * 0, t * 0 + 1]),
               header="COM\nx\nTimeStep v_t v_x_com v_v_com v_ke v_stage")
    (run_dir / "log.lammps").write_text(f"LONGRUNOUT steady step {stop} time {stop * dt:.12g} slope 0\n")
    (run_dir / "layer.json").write_text(json.dumps({"y_surface": Y_SURFACE, "h": H}))


def test_weight_stresses_reduce_to_one(case, tmp_path):
    _write_run(case, tmp_path)
    rows, summary = ist.bin_rows(case, tmp_path)
    bulk = [r for r in rows if r["bulk"]]
    assert len(bulk) >= 3
    for r in bulk:
        assert r["sigma_yy_over_N"] == pytest.approx(1.0, rel=1e-6)
        assert r["mu_virial_over_tan"] == pytest.approx(1.0, rel=1e-6)
        assert r["sxx_over_syy"] == pytest.approx(1.0, rel=1e-6)
        assert r["kinetic_share_yy"] == pytest.approx(0.004, rel=1e-6)
    assert summary["sigma_yy_over_N_bulk"] == pytest.approx(1.0, rel=1e-6)
    assert summary["mu_virial_bulk"] == pytest.approx(math.tan(math.radians(case.theta)), rel=1e-6)
    # the calibration's own measurement of the same profiles: I > 0 in the bulk
    assert summary["I_mean"] > 0 and summary["I_bulk_min"] > 0
    assert summary["I_min_I"] == pytest.approx(summary["I_bulk_min"])
    assert summary["top_depth_d"] <= summary["I_min_depth_d"] <= summary["bottom_depth_d"] < H / 0.1


def test_a_flipped_shear_stress_is_seen(case, tmp_path):
    _write_run(case, tmp_path, tau_sign=-1.0)
    _, summary = ist.bin_rows(case, tmp_path)
    assert summary["mu_virial_over_tan_bulk"] == pytest.approx(-1.0, rel=1e-6)


def test_a_run_without_its_steady_stop_is_refused(case, tmp_path):
    _write_run(case, tmp_path)
    (tmp_path / "log.lammps").write_text("LONGRUNOUT budget steady from_step 0\n")
    with pytest.raises(ValueError, match="did not reach its steady stop"):
        ist.bin_rows(case, tmp_path)
