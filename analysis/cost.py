"""What a LAMMPS run will cost, before running it (SLURM ``runtime``, planning).

CPU time = grains x steps / rate.  The rate is the measured speed of a
*flowing* layer on this 2-core workstation (5.8e6 atom-steps/s on one core,
1,254 disks at 18 deg; settled layers run ~4x faster, so this is an upper
bound); steps follow from the stage's longest allowed duration and the time
step.  See docs/performance.md for the measured scaling.
"""
from __future__ import annotations

import math

from analysis import decks, packing
from analysis.scenes import Case

ATOM_STEPS_PER_S = 5.8e6  # one core, flowing layer (measured)
MPI_EFFICIENCY = 0.75  # 2 ranks gave 3e7 vs 2e7 atom-steps/s on a settled layer (1.5x)


def run_steps(case: Case, stage: str) -> int:
    """Upper bound on the steps of ``stage`` ('settle' or 'flow') of ``case``."""
    dt = decks.time_step(case.material, case.numerics)
    if stage == "settle":
        seconds = decks.SETTLE_MAX_S + 2.0  # plus the free-fall time (~1-2 s)
    elif stage == "flow":
        seconds = case.duration_s + (case.flat_max_s if case.has_flat else 0.0)
    else:
        raise ValueError(f"stage must be 'settle' or 'flow', got {stage!r}")
    return decks.steps(seconds, dt)


def cpu_seconds(case: Case, stage: str) -> float:
    """Upper-bound CPU seconds (one core) of a stage."""
    grains = packing.grains_for_thickness(case.h_d * case.material["d"], case.width_d * case.material["d"],
                                          case.material["d"]) + int(case.width_d)
    return grains * run_steps(case, stage) / ATOM_STEPS_PER_S


def runtime_minutes(case: Case, stage: str, ranks: int = 1, safety: float = 2.0) -> int:
    """Wall-time request [min] for a SLURM job running ``stage`` on ``ranks`` MPI ranks."""
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1, got {ranks}")
    speedup = 1.0 if ranks == 1 else ranks * MPI_EFFICIENCY
    return max(5, int(math.ceil(safety * cpu_seconds(case, stage) / speedup / 60.0)) + 2)
