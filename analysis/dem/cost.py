"""What a LAMMPS run will cost, before running it (SLURM ``runtime``, job order, planning).

The model is *measured*: its constants are fitted by the benchmark suite to every
settle and flow run of its performance studies (``bench/results/scaling.csv``, and the
windows of the ``timing`` study, ``bench/results/timing.csv``) and written to
``bench/results/cost_model.json``; its copy ``analysis/dem/data/cost_model.json`` (package data,
so an installed package has it) is what this module reads at import.  One command refits the
bench's copy when its inputs changed and copies it into the package (``REGENERATE``; the two copies
are kept equal by tests/test_package_data.py; docs/performance.md section 2):

    atoms = per_d2 h_d W_d + per_d_width W_d                          (base row + flowing layer)
    cpu   = (c0 + c1 dt) H S N atoms steps f_pair_style + overhead_s    [s, one core]
    N     = 1 + skin_cost_per_d (skin_d - skin_ref_d)                          (more pairs in a larger skin)
    S     = 1 + build_cost * builds_per_surface_step * u_s dt / (skin_d d)    (speed factor)
    H     = 1 + thickness_cost_per_d * max(h_d - thickness_ref_d, 0)          (thickness factor)
    steps = duration / dt,   dt = analysis.dem.contact.time_step(dt_factor, E, d, rho_p)

c0 + c1 dt is the cost of a layer flowing slowly (the scaling runs: 2 s from rest).  S is what
speed adds: with ``neigh_modify check yes`` the neighbour lists (and the contact histories they
carry) are rebuilt whenever a grain has moved half the skin, so a layer whose surface moves at
u_s [m/s] triggers ``builds_per_surface_step * u_s dt / skin`` extra builds per step (fitted to the
timing windows), each costing ``build_cost`` steps of a slow layer (refitted, with the thickness
term H for layers thicker than the scaling runs, on the loop times of the paper set's own runs,
``bench/results/paper_cost_check.csv``; the timing windows' own value is ``build_cost_timing``).  The expected
surface speed of a case is the one-mode theory's (:func:`expected_surface_speed`): the time mean
of v_COM over the stage's bound, divided by the Bagnold ratio v_COM / u_s = 3/5.  Settling lasts
about (s0 + s_per_d2 h_d^2) (E / E_ref)^E_exponent seconds of simulated time.  Requests for a
stage use its *upper bound* (:func:`analysis.dem.stage_bounds.stage_bound_s`), so they cover a
run that uses all of it.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from analysis.dem.contact import time_step
from analysis.dem.stage_bounds import stage_bound_s
from analysis.scenes import Case

MODEL_FILE = Path(__file__).resolve().parent / "data" / "cost_model.json"  # package data
REGENERATE = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 ../analysis/dem/data/cost_model.json"
BAGNOLD_COM_OVER_SURFACE = 0.6  # v_COM / u_s of the steady Bagnold profile (theory.steady_com_velocity)


def load_model(path=MODEL_FILE) -> dict:
    """The fitted cost model (``cost_model.json``); a clear error if it is missing or incomplete."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: the measured cost model is missing; regenerate it with `{REGENERATE}` "
                                "(bench/README.md)")
    model = json.loads(path.read_text())
    for section, keys in (("atoms", ("per_d2", "per_d_width")),
                          ("flow", ("cpu_per_atom_step_s", "cpu_per_atom_step_per_dt", "overhead_s",
                                    "pair_style_factor")),
                          ("settle", ("s0", "s_per_d2", "E_ref", "E_exponent"))):
        missing = [k for k in keys if k not in model.get(section, {})]
        if missing:
            raise KeyError(f"{path}: {section}.{missing[0]} missing; regenerate it with `{REGENERATE}`")
    # a model fitted before the timing study has no speed factor: S = 1 (a slow layer)
    speed = model.setdefault("speed", {"builds_per_surface_step": 0.0, "build_cost": 0.0, "source": "not measured"})
    missing = [k for k in ("builds_per_surface_step", "build_cost") if k not in speed]
    if missing:
        raise KeyError(f"{path}: speed.{missing[0]} missing; regenerate it with `{REGENERATE}`")
    return model


MODEL = load_model()
ATOMS_PER_D2 = MODEL["atoms"]["per_d2"]
ATOMS_PER_D_WIDTH = MODEL["atoms"]["per_d_width"]
CPU_PER_ATOM_STEP = MODEL["flow"]["cpu_per_atom_step_s"]             # [s]
CPU_PER_ATOM_STEP_PER_DT = MODEL["flow"]["cpu_per_atom_step_per_dt"]  # [s per atom-step per s of time step]
CPU_OVERHEAD_S = MODEL["flow"]["overhead_s"]
PAIR_STYLE_COST = dict(MODEL["flow"]["pair_style_factor"])          # CPU relative to pair_style granular
# Extra neighbour-list builds per step per (surface displacement per step / skin), and the cost
# of one build in steps of a slowly flowing layer (timing study).
BUILDS_PER_SURFACE_STEP = MODEL["speed"]["builds_per_surface_step"]
BUILD_COST = MODEL["speed"]["build_cost"]
# Cost per atom-step of layers thicker than the scaling runs (more contacts under more weight).
THICKNESS_COST_PER_D = MODEL["speed"].get("thickness_cost_per_d", 0.0)
THICKNESS_REF_D = MODEL["speed"].get("thickness_ref_d", 48.0)
# Cost per atom-step of a larger skin at rest (more pairs in the lists), per d of skin above SKIN_REF_D
# (the timing study's windows at rest; lrobench/performance/cost_fit.py fit_speed).
SKIN_COST_PER_D = MODEL["speed"].get("skin_cost_per_d", 0.0)
SKIN_REF_D = MODEL["speed"].get("skin_ref_d", 0.3)
SETTLE_S0 = MODEL["settle"]["s0"]                                   # [s of simulated time]
SETTLE_S_PER_D2 = MODEL["settle"]["s_per_d2"]
SETTLE_E_REF = MODEL["settle"]["E_ref"]                             # [Pa]
SETTLE_E_EXPONENT = MODEL["settle"]["E_exponent"]
# Speed-up per rank, measured by the suite's ranks study (None: not measured,
# then a request assumes no speed-up, which is too long rather than too short).
MPI_EFFICIENCY = MODEL.get("mpi_efficiency")


def predicted_atoms(h_d: float, width_d: float) -> float:
    """Grains (flowing + base) of a settled h_d x width_d layer."""
    return ATOMS_PER_D2 * h_d * width_d + ATOMS_PER_D_WIDTH * width_d


def extra_builds_per_step(u_surface: float, dt: float, skin_d: float, d: float = 0.1) -> float:
    """Neighbour-list builds per step that a surface speed ``u_surface`` [m/s] adds (time step
    ``dt`` [s], skin ``skin_d`` [d], grain diameter ``d`` [m])."""
    return BUILDS_PER_SURFACE_STEP * u_surface * dt / (skin_d * d)


def thickness_factor(h_d: float) -> float:
    """Cost per atom-step of an h_d-thick layer relative to the scaling runs' (at most THICKNESS_REF_D)."""
    return 1.0 + THICKNESS_COST_PER_D * max(h_d - THICKNESS_REF_D, 0.0)


def neighbour_factor(skin_d: float) -> float:
    """Cost per atom-step with a skin of ``skin_d`` [d] relative to SKIN_REF_D, at rest (more pairs)."""
    return 1.0 + SKIN_COST_PER_D * (skin_d - SKIN_REF_D)


def speed_factor(u_surface: float, dt: float, skin_d: float = 0.3, d: float = 0.1) -> float:
    """Cost per atom-step of a layer whose surface moves at ``u_surface`` [m/s], relative to a slow one."""
    return 1.0 + BUILD_COST * extra_builds_per_step(u_surface, dt, skin_d, d)


def predict_cpu_seconds(h_d: float, width_d: float, duration_s: float, E: float, dt_factor: float,
                        d: float = 0.1, rho_p: float = 2500.0, pair_style: str = "granular",
                        u_surface: float = 0.0, skin_d: float = 0.3) -> float:
    """CPU seconds (one core) of ``duration_s`` of flow of an h_d x width_d layer whose free
    surface moves at ``u_surface`` [m/s] on average (0: a slow layer), neighbour skin ``skin_d`` [d].

    For an acceleration run whose duration is a fixed multiple of the time scale
    T ~ h^{3/2}, cpu ~ h^{5/2} W (slow) to h^4 W (surface speed ~ h^{3/2}).  With MPI ranks the
    CPU stays about the same or grows (wall ~ cpu / ranks at best).
    """
    for name, value in (("h_d", h_d), ("width_d", width_d), ("duration_s", duration_s), ("E", E),
                        ("dt_factor", dt_factor), ("d", d), ("rho_p", rho_p), ("skin_d", skin_d)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value!r}")
    if not (isinstance(u_surface, (int, float)) and math.isfinite(u_surface) and u_surface >= 0):
        raise ValueError(f"u_surface must be >= 0, got {u_surface!r}")
    if pair_style not in PAIR_STYLE_COST:
        raise ValueError(f"pair_style must be one of {sorted(PAIR_STYLE_COST)} (the styles measured in "
                         f"{MODEL_FILE.name}), got {pair_style!r}")
    dt = time_step(dt_factor, E, d, rho_p)
    steps = math.ceil(duration_s / dt)
    per_atom_step = ((CPU_PER_ATOM_STEP + CPU_PER_ATOM_STEP_PER_DT * dt) * PAIR_STYLE_COST[pair_style]
                     * speed_factor(u_surface, dt, skin_d, d) * thickness_factor(h_d) * neighbour_factor(skin_d))
    return per_atom_step * predicted_atoms(h_d, width_d) * steps + CPU_OVERHEAD_S


def predict_settle_cpu_seconds(h_d: float, width_d: float, E: float, dt_factor: float, d: float = 0.1,
                               rho_p: float = 2500.0, pair_style: str = "granular") -> float:
    """Typical CPU seconds of settling an h_d x width_d packing (the fitted settle duration)."""
    seconds = (SETTLE_S0 + SETTLE_S_PER_D2 * h_d**2) * (E / SETTLE_E_REF) ** SETTLE_E_EXPONENT
    return predict_cpu_seconds(h_d, width_d, max(seconds, 0.1), E, dt_factor, d, rho_p, pair_style)


def expected_surface_speed(case: Case, seconds: float) -> float:
    """Time-mean surface speed [m/s] of the slope stage of ``case`` over its first ``seconds`` [s].

    One-mode theory (Eq. 11 with ``case.steady_rheology``, the rheology that also sizes the steady
    window): v_COM(t) = v_inf (1 - exp(-t/T)), whose mean over [0, s] is v_inf (1 - T/s (1 - e^{-s/T})),
    divided by the Bagnold ratio 3/5.  0 at or below the angle of repose of that rheology.
    """
    import theory

    if seconds <= 0:
        return 0.0
    d, g = case.material["d"], case.material["g"]
    rh = theory.Rheology(**case.steady_rheology)
    try:
        v_inf = float(theory.steady_com_velocity(case.h_d * d, d, case.theta, rh, g=g))
        T = float(theory.acceleration_time(case.h_d * d, d, case.theta, rh, g=g))
    except ValueError:  # theta at or below the angle of repose: no steady flow, a slow layer
        return 0.0
    mean_com = v_inf * (1.0 - T / seconds * -math.expm1(-seconds / T))
    return mean_com / BAGNOLD_COM_OVER_SURFACE


def cpu_seconds(case: Case, stage: str) -> float:
    """Upper-bound CPU seconds (one core) of ``stage`` ('settle' or 'flow') of ``case``.

    The flow stage at the expected surface speed of its slope bound; a flat plane at half the
    speed reached on the slope (the layer decelerates from there to rest)."""
    seconds = stage_bound_s(case, stage)
    num, mat = case.numerics, case.material
    kwargs = dict(d=mat["d"], rho_p=mat["rho_p"], pair_style=num.get("pair_style", "granular"),
                  skin_d=num.get("skin_d", 0.3))
    if stage == "settle":
        return predict_cpu_seconds(case.h_d, case.width_d, seconds, num["E"], num["dt_factor"], **kwargs)
    slope = predict_cpu_seconds(case.h_d, case.width_d, case.duration_s, num["E"], num["dt_factor"],
                                u_surface=expected_surface_speed(case, case.duration_s), **kwargs)
    if not case.has_flat:
        return slope
    flat = predict_cpu_seconds(case.h_d, case.width_d, case.flat_max_s, num["E"], num["dt_factor"],
                               u_surface=0.5 * _speed_reached(case), **kwargs)
    return slope + flat - CPU_OVERHEAD_S  # one run, one start-up


def run_cpu_seconds(case: Case, seconds: float) -> float:
    """CPU seconds (one core) of a flow run of ``case`` that lasted ``seconds`` of simulated time
    (the measured length of a finished run: the cost check).  With a flat plane the run is split
    at the slope exit (:func:`slope_flat_split`): the slope part at its expected surface speed, the
    rest on the flat at half the surface speed of the exit (as :func:`cpu_seconds`)."""
    num, mat = case.numerics, case.material
    kwargs = dict(d=mat["d"], rho_p=mat["rho_p"], pair_style=num.get("pair_style", "granular"),
                  skin_d=num.get("skin_d", 0.3))
    t_slope, t_flat, u_flat = slope_flat_split(case, seconds)
    slope = predict_cpu_seconds(case.h_d, case.width_d, t_slope, num["E"], num["dt_factor"],
                                u_surface=expected_surface_speed(case, t_slope), **kwargs)
    if t_flat <= 0:
        return slope
    flat = predict_cpu_seconds(case.h_d, case.width_d, t_flat, num["E"], num["dt_factor"], u_surface=u_flat, **kwargs)
    return slope + flat - CPU_OVERHEAD_S  # one run, one start-up


def slope_flat_split(case: Case, seconds: float) -> tuple[float, float, float]:
    """(slope seconds, flat seconds, mean surface speed on the flat [m/s]) of a run of ``case`` that
    lasted ``seconds``: the slope up to the one-mode theory's exit time (Eq. 12, at most ``seconds``),
    the flat plane after it at half the surface speed of the exit.  Without a flat plane (or at or
    below the angle of repose of the rheology): (seconds, 0, 0)."""
    import theory

    if not case.has_flat:
        return seconds, 0.0, 0.0
    d, g = case.material["d"], case.material["g"]
    rh = theory.Rheology(**case.steady_rheology)
    try:
        t_slope = min(seconds, float(theory.slope_exit_time(case.H_com, case.h_d * d, d, case.theta, rh, g=g)))
        v_exit = float(theory.com_velocity(t_slope, case.h_d * d, d, case.theta, rh, g=g))
    except ValueError:
        return seconds, 0.0, 0.0
    return t_slope, seconds - t_slope, 0.5 * v_exit / BAGNOLD_COM_OVER_SURFACE


def _speed_reached(case: Case) -> float:
    """Surface speed [m/s] at the end of the slope bound (one-mode theory, as expected_surface_speed)."""
    import theory

    d, g = case.material["d"], case.material["g"]
    try:
        v = float(theory.com_velocity(case.duration_s, case.h_d * d, d, case.theta,
                                      theory.Rheology(**case.steady_rheology), g=g))
    except ValueError:
        return 0.0
    return v / BAGNOLD_COM_OVER_SURFACE


def runtime_minutes(case: Case, stage: str, ranks: int = 1, safety: float = 1.5) -> int:
    """Wall-time request [min] for a SLURM job running ``stage`` on ``ranks`` MPI ranks."""
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1, got {ranks}")
    speedup = 1.0 if ranks == 1 or MPI_EFFICIENCY is None else max(1.0, ranks * MPI_EFFICIENCY)
    return max(5, int(math.ceil(safety * cpu_seconds(case, stage) / speedup / 60.0)) + 2)


# Fraction of a stage's upper bound that runs typically use, only to order jobs
# (longest first): a steady-state stop comes well before duration_s, a slope of
# H_COM/sin(theta) plus the flat plane well before duration_s + flat_max_s.
# Guesses: the order matters, not the values; the suite's default_run study
# measures them (bench/results/default_run.json, "fraction_of_bound").
EXPECTED_FRACTION = {"duration": 1.0, "steady": 0.4, "distance": 0.2}


def expected_cpu_seconds(case: Case) -> float:
    """Typical CPU seconds of the flow stage of ``case`` (for job ordering)."""
    return EXPECTED_FRACTION[case.slope_stop] * cpu_seconds(case, "flow")
