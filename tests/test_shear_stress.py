"""The plane-shear stress-bookkeeping check (analysis.science.calibration.shear_stress): its deck, and its
reduction on a synthetic log and dump whose stresses, torques and drift are known by hand (no DEM run)."""
from pathlib import Path

import pytest

from analysis.dem.shear import shear_values
from analysis.science.calibration import shear_stress as ss

ROOT = Path(__file__).resolve().parents[1]
HEADER = ("Step Time Lx Ly Xy Xlo Ylo c_stress[1] c_stress[2] c_stress[4] c_check_ke[1] c_check_ke[2] "
          "c_check_ke[4] c_check_virial[1] c_check_virial[2] c_check_virial[4] v_gdot")


@pytest.fixture(scope="module")
def case():
    return ss._case(ROOT / "config" / "shear.yaml", "plane_shear", "I0.0375_s1")


def test_the_check_runs_after_the_steady_stop(case):
    deck = ss.check_deck(case)
    stop = deck.index("LONGRUNOUT shear_steady")
    tail = deck[stop:]
    block = shear_values(case)["block"]
    assert tail.count(f"run             {block} post no") == ss.CHECK_STRAINS
    assert "dump            check_atoms all custom" in tail
    assert f"thermo          {block // ss.FRAMES_PER_STRAIN}" in tail


def _write(run_dir: Path, steps=(100, 200, 300)):
    # cell 2 m x 1 m (area 2), two unit masses at y = 0.25 and 0.75, the streaming profile gdot*y plus
    # a uniform drift of 0.5 m/s, torques 1 + 1 N m, spin growing so that d/dt sum I w = 2 exactly
    # (I = m r^2 / 2 = 0.005 kg m^2 each: omega grows by 200 rad/s per second)
    log = [HEADER]
    dump = []
    for k, step in enumerate(steps):
        t = 0.5 * k
        log.append(f"{step} {t} 2 1 0 0 0 100 100 -30 0.25 1 -0.3 99.75 99 -29.7 1")
        omega = 200.0 * t
        dump += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", "2", "ITEM: BOX BOUNDS xy xz yz pp pp pp",
                 "0 2 0", "0 1 0", "-0.5 0.5 0", "ITEM: ATOMS id x y vx vy mass radius tqz omegaz",
                 f"1 0.5 0.25 0.75 0 1 0.1 1 {omega}", f"2 1.5 0.75 1.25 0 1 0.1 1 {omega}"]
    log.append("Loop time of 1 on 1 procs for 300 steps with 2 atoms")
    (run_dir / "log.lammps").write_text("\n".join(log) + "\n")
    (run_dir / "check_atoms.dump").write_text("\n".join(dump) + "\n")


def test_reduce_by_hand(case, tmp_path):
    _write(tmp_path)
    row = ss.reduce(case, tmp_path)
    assert row["frames"] == 3
    assert row["mu_xy"] == pytest.approx(0.3)
    assert row["asym"] == pytest.approx(2.0 / 2.0 / 100.0)  # sum of torques / area / p_yy
    assert row["asym_exact"] == pytest.approx(0.01)
    assert row["kinetic_yy"] == pytest.approx(0.01)
    assert row["kinetic_xy"] == pytest.approx(0.01)
    assert row["kinetic_xx_drift"] == pytest.approx(2 * 0.25 / 2 / 100)
    assert row["kinetic_check"] == pytest.approx(1.0)


def test_too_few_frames_is_an_error(case, tmp_path):
    _write(tmp_path, steps=(100, 200))
    with pytest.raises(ValueError, match="frames of the check"):
        ss.reduce(case, tmp_path)
