"""Which job runs when: list scheduling of a set of runs on a few cores (a pure function).

Snakemake starts, whenever cores are free, the ready jobs (every input made) of highest
``priority`` that fit in the free cores (its greedy scheduler: sorted by priority, first fit;
the default ILP scheduler maximises the summed priority of what it starts, which is the same
choice when every job needs one core).  :func:`list_schedule` replays that on predicted or
measured run times, so that a job order (the ``priority:`` of ``workflow/rules/flow.smk``) and a
choice of MPI ranks can be judged before a set runs: its makespan against the lower bound
max(total CPU / cores, longest job).

A job of ``ranks`` r > 1 takes r cores for cpu_s / (r e) seconds of wall time, e the measured
efficiency per rank (``analysis.dem.cost.MPI_EFFICIENCY``).  Times are in seconds.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Job:
    """One job: ``cpu_s`` [s] on one core, started by ``priority`` (higher first) once every job
    named in ``after`` has ended; ``ranks`` cores while it runs."""

    name: str
    cpu_s: float
    priority: float = 0.0
    ranks: int = 1
    after: tuple[str, ...] = ()


@dataclass(frozen=True)
class Slot:
    """When a job ran: [start_s, end_s) on ``ranks`` cores."""

    name: str
    start_s: float
    end_s: float
    ranks: int


def wall_seconds(job: Job, mpi_efficiency: float = 1.0) -> float:
    """Wall time [s] of ``job`` on its ranks: cpu_s on one rank, cpu_s / (ranks e) on more."""
    if job.ranks == 1:
        return job.cpu_s
    return job.cpu_s / (job.ranks * mpi_efficiency)


def _check(jobs: list[Job], cores: int, mpi_efficiency: float) -> None:
    if not (isinstance(cores, int) and cores >= 1):
        raise ValueError(f"cores must be an integer >= 1, got {cores!r}")
    if not (0 < mpi_efficiency <= 1):
        raise ValueError(f"mpi_efficiency must be in (0, 1], got {mpi_efficiency!r}")
    names = [j.name for j in jobs]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"job names must be unique, repeated: {dup}")
    known = set(names)
    for j in jobs:
        if not (math.isfinite(j.cpu_s) and j.cpu_s >= 0):
            raise ValueError(f"job {j.name}: cpu_s must be finite and >= 0, got {j.cpu_s!r}")
        if not (isinstance(j.ranks, int) and 1 <= j.ranks <= cores):
            raise ValueError(f"job {j.name}: ranks must be an integer in 1..cores = {cores}, got {j.ranks!r}")
        missing = [a for a in j.after if a not in known]
        if missing:
            raise ValueError(f"job {j.name}: waits for unknown job(s) {missing}")


def list_schedule(jobs, cores: int = 2, mpi_efficiency: float = 1.0) -> list[Slot]:
    """Replay of a scheduler on ``cores`` cores: at time 0 and at every job end, the ready jobs are
    taken by priority (ties: the order given) and each is started if its ranks fit in the free cores.

    Returns one :class:`Slot` per job, in start order.  Raises ValueError on a dependency cycle.
    """
    jobs = list(jobs)
    _check(jobs, cores, mpi_efficiency)
    order = {j.name: i for i, j in enumerate(jobs)}
    waiting = {j.name: set(j.after) for j in jobs}
    by_name = {j.name: j for j in jobs}
    done: set[str] = set()
    running: list[tuple[float, int, str]] = []  # (end_s, order, name) heap
    free, now, slots = cores, 0.0, []
    while len(done) < len(jobs):
        started = {s.name for s in slots}
        ready = sorted((by_name[n] for n, deps in waiting.items() if n not in started and deps <= done),
                       key=lambda j: (-j.priority, order[j.name]))
        for j in ready:
            if j.ranks <= free:
                end = now + wall_seconds(j, mpi_efficiency)
                heapq.heappush(running, (end, order[j.name], j.name))
                slots.append(Slot(j.name, now, end, j.ranks))
                free -= j.ranks
        if not running:
            raise ValueError(f"dependency cycle among {sorted(set(by_name) - done - started)}")
        now, _, name = heapq.heappop(running)
        ended = [name]
        while running and running[0][0] <= now:  # every job ending at the same time frees its cores
            ended.append(heapq.heappop(running)[2])
        for name in ended:
            done.add(name)
            free += by_name[name].ranks
    return slots


def makespan(slots) -> float:
    """Wall time [s] from the first start to the last end of a schedule."""
    slots = list(slots)
    return max((s.end_s for s in slots), default=0.0) - min((s.start_s for s in slots), default=0.0)


def lower_bound(jobs, cores: int = 2) -> float:
    """No schedule of ``jobs`` on ``cores`` one-rank cores ends sooner: max(total CPU / cores, longest)."""
    jobs = list(jobs)
    return max(sum(j.cpu_s for j in jobs) / cores, max((j.cpu_s for j in jobs), default=0.0))


def expected_cpu_seconds(case) -> float:
    """CPU seconds [s, one core] a flow run of ``case`` typically takes: the cost model
    (:func:`analysis.dem.cost.run_cpu_seconds`) for the stage's expected length
    (:func:`analysis.dem.stage_bounds.expected_stage_s`), not its upper bound."""
    from analysis.dem.cost import run_cpu_seconds
    from analysis.dem.stage_bounds import expected_stage_s

    return run_cpu_seconds(case, expected_stage_s(case))


def case_priority(case) -> int:
    """Snakemake ``priority`` of the flow jobs of ``case`` (workflow/rules/flow.smk): its expected
    CPU seconds, so the longest runs start first and no long run is left alone at the end."""
    return int(round(expected_cpu_seconds(case)))
