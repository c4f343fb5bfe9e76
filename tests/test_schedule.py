"""analysis.dem.schedule: list scheduling against schedules worked out by hand (no LAMMPS)."""
from __future__ import annotations

import pytest

from analysis.dem.schedule import Job, list_schedule, lower_bound, makespan, wall_seconds


def _times(slots):
    return {s.name: (round(s.start_s, 9), round(s.end_s, 9)) for s in slots}


def test_priority_and_dependencies_by_hand():
    # t=0: A (prio 3) and B (prio 2) start, C waits for a core, D waits for A.
    # t=3: B ends, C starts (D still waits).  t=4: A ends, D starts.  C ends at 5, D at 6.
    jobs = [Job("A", 4, 3), Job("B", 3, 2), Job("C", 2, 1), Job("D", 2, 0, after=("A",))]
    slots = list_schedule(jobs, cores=2)
    assert _times(slots) == {"A": (0, 4), "B": (0, 3), "C": (3, 5), "D": (4, 6)}
    assert [s.name for s in slots] == ["A", "B", "C", "D"]
    assert makespan(slots) == 6
    assert lower_bound(jobs, 2) == 5.5  # 11 s of CPU on 2 cores


def test_longest_first_against_longest_last():
    # one 5 s job and five 1 s jobs on 2 cores: first, it runs alone on one core while the
    # other takes the five short ones (ends at 5); last, it starts at 2 (after four 1 s jobs) and ends at 7.
    short = [Job(f"s{i}", 1, 1) for i in range(5)]
    assert makespan(list_schedule([Job("long", 5, 10)] + short, 2)) == 5
    assert makespan(list_schedule([Job("long", 5, 0)] + short, 2)) == 7
    assert lower_bound([Job("long", 5)] + short, 2) == 5


def test_ranks_wait_for_free_cores_and_run_faster():
    # A: 8 s of CPU on 2 ranks at efficiency 0.8 -> 5 s of wall, both cores; B, C after it.
    jobs = [Job("A", 8, 2, ranks=2), Job("B", 1, 1), Job("C", 1, 0)]
    assert wall_seconds(jobs[0], 0.8) == pytest.approx(5.0)
    slots = list_schedule(jobs, 2, mpi_efficiency=0.8)
    assert _times(slots) == {"A": (0, 5), "B": (5, 6), "C": (5, 6)}
    # B first: B and C take the cores at 0 (A does not fit in one), A runs 1-6.
    jobs = [Job("A", 8, 2, ranks=2), Job("B", 1, 3), Job("C", 1, 0)]
    assert _times(list_schedule(jobs, 2, mpi_efficiency=0.8)) == {"B": (0, 1), "C": (0, 1), "A": (1, 6)}


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="unique"):
        list_schedule([Job("A", 1), Job("A", 2)])
    with pytest.raises(ValueError, match="unknown"):
        list_schedule([Job("A", 1, after=("B",))])
    with pytest.raises(ValueError, match="ranks"):
        list_schedule([Job("A", 1, ranks=3)], cores=2)
    with pytest.raises(ValueError, match="cycle"):
        list_schedule([Job("A", 1, after=("B",)), Job("B", 1, after=("A",))])
    with pytest.raises(ValueError, match="cpu_s"):
        list_schedule([Job("A", float("nan"))])
