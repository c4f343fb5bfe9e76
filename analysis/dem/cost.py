"""What a LAMMPS run will cost, before running it (SLURM ``runtime``, planning).

The CPU time comes from the fit of measured runs in :mod:`analysis.dem.stability`
(``predict_cpu_seconds``: grains x steps x a cost per atom-step that grows
slightly with the time step; ``bench/scaling.py``, docs/performance.md);
the duration is the stage's *upper bound* (``duration_s`` on the slope plus
``flat_max_s``; settling at most 30 s plus the fall), so the request covers a
run that uses all of it.
"""
from __future__ import annotations

import math

from analysis.dem import decks
from analysis.scenes import Case
from analysis.dem.stability import predict_cpu_seconds

MPI_EFFICIENCY = 0.75  # measured: 2 ranks ran a case ~1.8x faster for ~10 % more CPU


def cpu_seconds(case: Case, stage: str) -> float:
    """Upper-bound CPU seconds (one core) of ``stage`` ('settle' or 'flow') of ``case``."""
    if stage == "settle":
        seconds = decks.SETTLE_MAX_S + 2.0  # plus the free-fall time (~1-2 s)
    elif stage == "flow":
        seconds = case.duration_s + (case.flat_max_s if case.has_flat else 0.0)
    else:
        raise ValueError(f"stage must be 'settle' or 'flow', got {stage!r}")
    num, mat = case.numerics, case.material
    return predict_cpu_seconds(case.h_d, case.width_d, seconds, num["E"], num["dt_factor"], d=mat["d"],
                               rho_p=mat["rho_p"], pair_style=num.get("pair_style", "granular"))


def runtime_minutes(case: Case, stage: str, ranks: int = 1, safety: float = 1.5) -> int:
    """Wall-time request [min] for a SLURM job running ``stage`` on ``ranks`` MPI ranks."""
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1, got {ranks}")
    speedup = 1.0 if ranks == 1 else ranks * MPI_EFFICIENCY
    return max(5, int(math.ceil(safety * cpu_seconds(case, stage) / speedup / 60.0)) + 2)


# Fraction of a stage's upper bound that runs typically use, measured on the
# default run (bench/measure_default_run.py): a steady-state stop comes after
# 0.2-0.6 of duration_s, a slope of H_COM/sin(theta) plus the flat plane after
# 0.1-0.3 of duration_s + flat_max_s.  Only used to order jobs (longest first).
EXPECTED_FRACTION = {"duration": 1.0, "steady": 0.4, "distance": 0.2}


def expected_cpu_seconds(case: Case) -> float:
    """Typical CPU seconds of the flow stage of ``case`` (for job ordering)."""
    return EXPECTED_FRACTION[case.slope_stop] * cpu_seconds(case, "flow")
