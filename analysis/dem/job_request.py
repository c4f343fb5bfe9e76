"""Wall-time request [min] of a job running one collapse, slide, threshold or plane-shear deck (SLURM ``runtime``).

The incline's rules (``settle``, ``run_flow``) ask :func:`analysis.dem.cost.runtime_minutes`:
the measured cost model's CPU seconds for the stage's upper bound, times ``SAFETY``, divided by
the measured MPI speed-up, plus 2 minutes, at least 5 (:func:`request_minutes`).  The decks of
the column collapse, the finite slide and the flow thresholds keep no checkpoints: a job
stopped at its time limit would start over and be stopped again.  So their request covers the
deck's whole step budget (each stage run to its cap: the deck's own ``*_max_steps``), with the
same margin:

    cpu = per_atom_step(dt, pair_style, skin_d, u_s) * atoms * steps_max + overhead_s   [s, one core]

``per_atom_step`` is the cost model's (:mod:`analysis.dem.cost`) for a slowly flowing layer, as
:mod:`analysis.dem.slide_cost` uses it; the threshold's preparation and test run at the speed
factor of a flow at ``v_flow``, as :func:`analysis.dem.threshold.predicted_cpu_s`.  ``atoms`` is
the deck's exact count (its initial data: grains, base, walls and gate).  The model is fitted to
incline layers; the runs of each kind so far took up to ``WALL_OVER_BUDGET[kind]`` times its
CPU for the steps they ran, in wall time, so the request is

    runtime = request_minutes(WALL_OVER_BUDGET[kind] * cpu, ranks)                      [min]

The runs stop (at rest, decided) well before their caps, so ``WALL_OVER_BUDGET[kind]`` is the
envelope over the tracked runs of the measured loop wall time (``loop_s``) over the model's CPU
*for the steps each run took* (same atoms, same CPU per atom-step), not over the whole budget's
CPU, which the unused part of the budget would dilute: a run that goes to its caps at its own
wall time per step is covered.  The steps taken: the ``steps`` column of docs/spreading/cases.csv
and docs/slide/cases.csv (every step of the deck's ``run`` commands, as ``loop_s`` sums their loop
times); docs/threshold/cases.csv records no step count, so a threshold run's steps are the
settling at its earliest end (the deck's ``t_min_s``: the settle length is not tracked, and the
shortest makes the factor the largest), the preparation's ``prep_steps`` (stop) and the test's
``t_test_s`` / dt (:func:`threshold_cpu_seconds` with ``t_test_s``).

The plane-shear cell (:mod:`analysis.dem.shear`, one rank) has no checkpoints either: its budget
is the deck's ``max_steps`` (whole steady-test blocks up to ``max_strain`` at the imposed shear
rate and the step) for every grain of the cell, at the slow layer's CPU per atom-step.  Its runs
stop when steady, well before that cap; its factor is defined as above, the steps each run took
from docs/plane_shear/run_costs.csv (written by :mod:`analysis.science.shear_costs`).
"""
from __future__ import annotations

import math

from analysis.dem import collapse, cost, packing, shear, slide, threshold
from analysis.dem.contact import time_step
from analysis.scenes import CollapseCase, ShearCase, SlideCase, ThresholdCase

SAFETY = 1.5  # the margin of analysis.dem.cost.runtime_minutes (tests/test_slurm_profile.py checks they agree)
# Upper envelopes, rounded up, of the wall time of the LAMMPS loop (``loop_s``) of every run in
# docs/spreading/cases.csv (config/collapse.yaml), docs/slide/cases.csv (config/slide_full.yaml),
# docs/threshold/cases.csv (config/threshold.yaml) and docs/plane_shear/run_costs.csv
# (config/shear.yaml) over the model's CPU seconds for the steps that run took (see the module's
# docstring); tests/test_slurm_profile.py recomputes them from those files.  To be refitted when
# the sweeps grow.
WALL_OVER_BUDGET = {"collapse": 4.6, "slide": 3.1, "threshold": 11.0, "shear": 12.0}


def request_minutes(cpu_s: float, ranks: int = 1, safety: float = SAFETY) -> int:
    """Wall-time request [min] for ``cpu_s`` CPU seconds (one core) run on ``ranks`` MPI ranks."""
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1, got {ranks}")
    if not (math.isfinite(cpu_s) and cpu_s >= 0):
        raise ValueError(f"cpu_s must be finite and >= 0, got {cpu_s!r}")
    speedup = 1.0 if ranks == 1 or cost.MPI_EFFICIENCY is None else max(1.0, ranks * cost.MPI_EFFICIENCY)
    return max(5, int(math.ceil(safety * cpu_s / speedup / 60.0)) + 2)


def per_atom_step_s(numerics: dict, material: dict, u_surface: float = 0.0) -> float:
    """CPU seconds per atom-step (one core) of a layer whose surface moves at ``u_surface`` [m/s]."""
    dt = time_step(numerics["dt_factor"], numerics["E"], material["d"], material["rho_p"])
    skin_d = numerics.get("skin_d", cost.SKIN_REF_D)
    return ((cost.CPU_PER_ATOM_STEP + cost.CPU_PER_ATOM_STEP_PER_DT * dt)
            * cost.PAIR_STYLE_COST[numerics.get("pair_style", "granular")]
            * cost.neighbour_factor(skin_d) * cost.speed_factor(u_surface, dt, skin_d, material["d"]))


def collapse_cpu_seconds(case: CollapseCase, steps: int | None = None) -> float:
    """CPU seconds (one core) of the collapse deck of ``case`` run for ``steps`` steps (default: to
    its fill and collapse caps)."""
    column = collapse.column_packing(case)
    if steps is None:
        v = collapse.collapse_values(case, column)
        steps = v["fill_max_steps"] + v["collapse_max_steps"]
    return per_atom_step_s(case.numerics, case.material) * column.x.size * steps + cost.CPU_OVERHEAD_S


def slide_cpu_seconds(case: SlideCase, steps: int | None = None) -> float:
    """CPU seconds (one core) of the slide deck of ``case`` run for ``steps`` steps (default: to its
    fill and slide caps)."""
    slope = slide.slope_packing(case)
    if steps is None:
        v = slide.slide_values(case, slope)
        steps = v["fill_max_steps"] + v["slide_max_steps"]
    return per_atom_step_s(case.numerics, case.material) * slope.n_atoms * steps + cost.CPU_OVERHEAD_S


def threshold_cpu_seconds(case: ThresholdCase, t_test_s: float | None = None) -> float:
    """CPU seconds (one core) of the threshold deck of ``case``: settling (a slow layer), then the
    preparation and the test at the surface speed of a flow at ``v_flow``.  Default: every stage
    to its cap.  With ``t_test_s`` [s], the steps of a run whose test was decided after
    ``t_test_s``: settling to the deck's earliest end (``t_min_s``), the whole preparation, the test
    for ``t_test_s`` / dt steps."""
    m = case.material
    p = packing.loose_packing(case.h_d, case.width_d, m["d"], case.seed)
    v = threshold.threshold_values(case, p.yhi - p.ylo, p.n_flow)
    atoms = p.n_flow + p.n_base
    if t_test_s is None:
        settle_steps, test_steps = v["settle_max_steps"], v["t_max_steps"]
    else:
        if not (math.isfinite(t_test_s) and t_test_s >= 0):
            raise ValueError(f"t_test_s must be finite and >= 0, got {t_test_s!r}")
        settle_steps, test_steps = round(v["t_min_s"] / v["dt"]), round(t_test_s / v["dt"])
    settle = per_atom_step_s(case.numerics, m) * atoms * settle_steps
    run_steps = v.get("prep_steps", 0) + test_steps
    run = per_atom_step_s(case.numerics, m, u_surface=case.v_flow / cost.BAGNOLD_COM_OVER_SURFACE) * atoms * run_steps
    return settle + run + cost.CPU_OVERHEAD_S


def shear_cpu_seconds(case: ShearCase, steps: int | None = None) -> float:
    """CPU seconds (one core) of the plane-shear deck of ``case`` run for ``steps`` steps (default:
    its cap ``max_steps``, every block up to ``max_strain``) with every grain of the cell."""
    v = shear.shear_values(case)
    n = v["max_steps"] if steps is None else steps
    return per_atom_step_s(case.numerics, case.material) * v["n_grains"] * n + cost.CPU_OVERHEAD_S


def runtime_minutes(case, ranks: int = 1) -> int:
    """Wall-time request [min] of the job running the deck of ``case`` (a collapse, slide,
    threshold or plane-shear case) on ``ranks`` MPI ranks."""
    for cls, kind, cpu in ((CollapseCase, "collapse", collapse_cpu_seconds), (SlideCase, "slide", slide_cpu_seconds),
                           (ThresholdCase, "threshold", threshold_cpu_seconds), (ShearCase, "shear", shear_cpu_seconds)):
        if isinstance(case, cls):
            return request_minutes(WALL_OVER_BUDGET[kind] * cpu(case), ranks)
    raise TypeError(f"no deck budget for a {type(case).__name__} "
                    "(expected a collapse, slide, threshold or shear case)")
