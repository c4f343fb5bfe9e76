"""`python -m analysis.dem.status` on a fake results tree (no LAMMPS)."""
import os

import pytest
import yaml

from analysis.dem import status
from analysis.scenes import cases_from_config, validate_config

CONFIG = {
    "fidelities": {"f": {"E": 1.31e9, "dt_factor": 10}},
    "scenes": {"s": {"fidelity": "f", "h_d": [12, 24], "theta": [20, 22], "width_d": [16], "duration_s": 10}},
}
DECK = """# a rendered flow deck (only what the status reads)
timestep        0.001
fix             slope_end all halt 10 v_x_com >= 2.0 error continue
run             10000
unfix           slope_end
run             5000   # flat stage
"""
HEADER = "   Step          Time         v_x_com        v_v_com          v_ke         CPULeft    "


def _rows(steps, end, wall_per_step=0.002, start=0, dt=0.001):
    """Thermo rows as LAMMPS prints them: cpuremain = elapsed * steps left / steps done (in this run)."""
    lines = []
    for step in steps:
        cpuremain = wall_per_step * (end - step) if step > start else 0.0  # = elapsed * left / done
        lines.append(f"{step:10d}   {step * dt:<12g}   0.1   0.2   0.3   {cpuremain:g}")
    return lines


def _running(folder, deck, log_lines, deck_name="in.flow.lmp"):
    folder.mkdir(parents=True)
    (folder / deck_name).write_text(deck)
    (folder / "log.lammps").write_text("LAMMPS (22 Jul 2025)\n" + "\n".join(log_lines) + "\n")
    return folder


def test_progress_in_the_first_run_of_a_deck():
    log = [HEADER] + _rows(range(0, 5000, 1000), end=10000)
    p = status.progress(DECK, "\n".join(log))
    assert p.time_s == pytest.approx(4.0)
    # left: 6000 steps of this run and the 5000 of the next, 11 s simulated, at 0.5 simulated s per wall s
    assert p.target_s == pytest.approx(15.0)
    assert p.rate == pytest.approx(0.5)
    assert p.left_s == pytest.approx(22.0)


def test_progress_after_an_early_stop_counts_the_next_run_from_where_it_started():
    first = [HEADER] + _rows(range(0, 8000, 1000), end=10000) + [
        "Fix halt condition for fix-id slope_end met on step 8000 with value 2.0",
        "Loop time of 16 on 1 procs for 8000 steps with 209 atoms", ""]
    second = [HEADER] + _rows(range(8000, 11001, 1000), end=13000, wall_per_step=0.004, start=8000)
    p = status.progress(DECK, "\n".join(first + second))
    assert p.time_s == pytest.approx(11.0)
    assert p.target_s == pytest.approx(13.0)  # the flat stage started at step 8000: at most 5000 steps
    assert p.rate == pytest.approx(0.25)  # the recent lines (this run), not the average since the start
    assert p.left_s == pytest.approx(8.0)


def test_without_two_timed_lines_cpuremain_is_the_estimate():
    log = [HEADER, "         0   0   0 0 0 0", "      1000   1.0   0 0 0 42.5"]
    p = status.progress(DECK, "\n".join(log))
    assert p.rate is None and p.left_s == pytest.approx(42.5)
    assert status.progress(DECK, "LAMMPS (22 Jul 2025)\nReading restart file ...\n").time_s is None


def test_deck_plan_reads_timestep_and_runs():
    assert status.deck_plan(DECK) == (0.001, [(10000, False), (5000, False)])
    assert status.deck_plan("timestep 0.5\nrun 100 upto\n# run 7\n") == (0.5, [(100, True)])


def test_fake_results_tree_done_running_waiting(tmp_path):
    config = validate_config(CONFIG)
    results = tmp_path / "results"
    (results / "packings/f/h12_w16_s1").mkdir(parents=True)
    (results / "packings/f/h12_w16_s1/settled.restart").write_text("")
    settle_deck = "timestep 0.001\nrun 30000\n"
    _running(results / "packings/f/h24_w16_s1/.settled.restart.run-abc", settle_deck,
             ["Step Time v_ke_per_mass CPULeft"] + [f"{s} {s * 0.001:g} 1e-3 {0.001 * (30000 - s):g}"
                                                     for s in (0, 1000, 2000, 3000)], deck_name="in.settle.lmp")
    (results / "s/h12_theta20/lammps").mkdir(parents=True)
    folder = _running(results / "s/h12_theta22/.lammps.run-x1", DECK, [HEADER] + _rows(range(0, 5000, 1000), 10000))
    # a scratch folder without a log (LAMMPS not started yet) does not count as running
    (results / "s/h24_theta20/.lammps.run-x2").mkdir(parents=True)
    now = (folder / "log.lammps").stat().st_mtime
    rows = {s.label: s for s in status.workflow_status(config, results, now=now)}
    assert list(rows) == ["packings/f/h12_w16_s1", "packings/f/h24_w16_s1", "s/h12_theta20", "s/h12_theta22",
                          "s/h24_theta20", "s/h24_theta22"]
    assert [rows[k].state for k in rows] == ["done", "running", "done", "running", "waiting", "waiting"]
    flow = rows["s/h12_theta22"]
    assert flow.folder == folder and flow.progress.time_s == pytest.approx(4.0)
    assert flow.progress.left_s == pytest.approx(22.0)
    settle = rows["packings/f/h24_w16_s1"]
    assert settle.progress.time_s == pytest.approx(3.0) and settle.progress.target_s == pytest.approx(30.0)
    text = status.report(list(rows.values()))
    assert "s/h12_theta22" in text and "t = 4 s of at most 15 s (27 %)" in text and "~22 s left" in text
    assert text.splitlines()[-1] == "2 done, 2 running, 2 waiting (of 6 LAMMPS runs)"


def test_a_silent_log_is_flagged_and_its_silence_taken_from_the_time_left(tmp_path):
    folder = _running(tmp_path / "results/s/h12_theta22/.lammps.run-x1", DECK,
                      [HEADER] + _rows(range(0, 5000, 1000), 10000))
    old = (folder / "log.lammps").stat().st_mtime - 3600
    os.utime(folder / "log.lammps", (old, old))
    (case,) = [c for c in cases_from_config(validate_config(CONFIG)) if c.name == "h12_theta22"]
    row = status.flow_status(case, tmp_path / "results")
    assert row.state == "running" and row.progress.silent_s > 3000 and row.progress.left_s == 0.0
    assert "log silent for" in status.describe(row)


def test_command_line(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    assert status.main([str(tmp_path / "results"), "--configfile", str(path)]) == 0
    out = capsys.readouterr().out
    assert "s/h24_theta22" in out and "0 done, 0 running, 6 waiting" in out
    path.write_text("scenes: {s: {h_d: [-1], theta: [20]}}\n")
    assert status.main([str(tmp_path / "results"), "--configfile", str(path)]) == 2
    assert "scenes.s.h_d[0]" in capsys.readouterr().err
