"""Refuse cases that would run for weeks, before anything runs.

The cost model (:func:`analysis.dem.cost.cpu_seconds`: grains x steps x a
measured cost per atom-step, for the stage's longest allowed duration) predicts
each case's CPU time from its config alone.  A case predicted to need more than
:data:`MAX_CPU_DAYS` CPU-days is almost always a typing slip (``h_d: [2400]``,
``duration_s: 2e5``, ``dt_factor: 0.01``); config validation refuses it, naming
the scene, the case, the keys that drive the cost and the predicted time, unless
``allow_expensive: true``.
"""
from __future__ import annotations

from analysis.dem.contact import time_step
from analysis.dem.cost import cpu_seconds, predicted_atoms
from analysis.scenes import Case, refuse_or_warn

# 30 CPU-days: the paper's own fidelity (config/paper.yaml) needs at most ~1.1
# CPU-days per case; a month of CPU for one run is beyond any plan of this project.
MAX_CPU_DAYS = 30.0
DAY_S = 86400.0


def describe_cost(case: Case) -> str:
    """The predicted CPU time of a case's flow stage and the keys that drive it, in words."""
    num, mat = case.numerics, case.material
    dt = time_step(num["dt_factor"], num["E"], mat["d"], mat["rho_p"])
    span = case.duration_s + (case.flat_max_s if case.has_flat else 0.0)
    span_keys = "duration_s + flat_max_s" if case.has_flat else "duration_s"
    days = cpu_seconds(case, "flow") / DAY_S
    return (f"predicted {days:.3g} CPU-days (h_d = {case.h_d:g}, width_d = {case.width_d:g}: "
            f"~{predicted_atoms(case.h_d, case.width_d):.0f} grains; {span_keys} = {span:g} s at dt = {dt:.3g} s: "
            f"{span / dt:.3g} steps; fidelity '{case.fidelity}': E = {num['E']:.3g} Pa, dt_factor = {num['dt_factor']:g})")


def check_budget(config: dict, cases) -> list[str]:
    """Cases predicted above :data:`MAX_CPU_DAYS`; raises :class:`ConfigError` unless ``allow_expensive``."""
    problems = [f"scenes.{c.scene} (case {c.name}): {describe_cost(c)} > {MAX_CPU_DAYS:g} CPU-days"
                for c in cases if cpu_seconds(c, "flow") > MAX_CPU_DAYS * DAY_S]
    return refuse_or_warn(config, problems, "cases predicted to run for more than a month of CPU "
                          "(cost model analysis.dem.cost)",
                          "shorten duration_s / flat_max_s, thin h_d or width_d, raise dt_factor; or ",
                          "allow_expensive")
