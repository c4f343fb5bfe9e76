"""How long each LAMMPS stage of a case may run: its upper bound in simulated seconds.

One place for the bounds that both the decks (:mod:`analysis.dem.decks`: the step budget of a
stage) and the cost model (:mod:`analysis.dem.cost`: a request covers a run that uses all of it)
need, so that neither imports the other for them.
"""
from __future__ import annotations

from analysis.scenes import Case

# Settling: at most this long [s] after the free fall from the top of the loose packing (a 96 d
# layer settles in well under this; not at rest by then = the rule fails).
SETTLE_MAX_S = 30.0
# The free fall itself, for a bound without the packing's height (1-2 s for 24-96 d layers of
# d = 0.1 m grains; the deck uses the packing's own sqrt(2 h_box / g) + 0.5 s).
SETTLE_FALL_BOUND_S = 2.0


def stage_bound_s(case: Case, stage: str) -> float:
    """Longest simulated time [s] of ``stage`` of ``case``: 'settle' (SETTLE_MAX_S plus the fall)
    or 'flow' (``duration_s`` on the slope, plus ``flat_max_s`` with a flat plane)."""
    if stage == "settle":
        return SETTLE_MAX_S + SETTLE_FALL_BOUND_S
    if stage == "flow":
        return case.duration_s + (case.flat_max_s if case.has_flat else 0.0)
    raise ValueError(f"stage must be 'settle' or 'flow', got {stage!r}")


# Where a stage typically stops, measured on the flow runs of ``make paper``
# (bench/results/paper_cost_check.csv; tests/test_stage_bounds.py recomputes both from it):
# a steady stop comes STEADY_EXTRA_T acceleration times T (Eq. 9) after the detector's shortest
# window steady_min_T T (median over the 18 steady runs; range 3.1-10.2), a flat plane's rest
# FLAT_EXTRA_TBAR flat decay times Tbar (Eq. 16) after the slope exit (Eq. 12; median over 49 runs, range -0.11-0.38).
STEADY_EXTRA_T = 4.8
FLAT_EXTRA_TBAR = 0.24


def expected_stage_s(case: Case) -> float:
    """Simulated time [s] a flow run of ``case`` typically lasts (its upper bound at most): the
    one-mode theory's times with the measured offsets above; for ordering jobs and planning, not a
    bound (single runs differ from it by tens of per cent: the steady stop waits for noise)."""
    import theory

    bound = stage_bound_s(case, "flow")
    if case.slope_stop == "duration":
        return bound
    d, g = case.material["d"], case.material["g"]
    rh = theory.Rheology(**case.steady_rheology)
    try:
        if case.slope_stop == "steady":
            # the T that sizes the detector's window (analysis.scenes: Case.acceleration_time_s)
            return min(bound, (case.steady_min_T + STEADY_EXTRA_T) * case.acceleration_time_s)
        t_exit = float(theory.slope_exit_time(case.H_com, case.h_d * d, d, case.theta, rh, g=g))
        flat = float(theory.flat_transient_time(case.h_d * d, d, case.theta, rh, g=g)) if case.has_flat else 0.0
    except ValueError:  # at or below the angle of repose of the rheology: the run uses its bound
        return bound
    return min(bound, t_exit + FLAT_EXTRA_TBAR * flat)
