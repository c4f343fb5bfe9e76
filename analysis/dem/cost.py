"""What a LAMMPS run will cost, before running it (SLURM ``runtime``, job order, planning).

The model is *measured*: its constants are fitted by the benchmark suite to every
settle and flow run of its performance studies (``bench/results/scaling.csv``) and
written to ``bench/results/cost_model.json``, which this module reads at import
(regenerate both with ``.venv/bin/snakemake -s bench/Snakefile --directory bench -j1
results/cost_model.json``; docs/performance.md section 2):

    atoms = per_d2 h_d W_d + per_d_width W_d                          (base row + flowing layer)
    cpu   = (c0 + c1 dt) atoms steps f_pair_style + overhead_s         [s, one core]
    steps = duration / dt,   dt = analysis.dem.contact.time_step(dt_factor, E, d, rho_p)

The dt term is the neighbour-list rebuilds (grains cross the skin in fewer steps
when dt is larger).  Settling lasts about (s0 + s_per_d2 h_d^2) (E / E_ref)^E_exponent
seconds of simulated time.  Requests for a stage use its *upper bound* (``duration_s`` on the slope plus
``flat_max_s``; settling at most ``decks.SETTLE_MAX_S`` plus the fall), so they
cover a run that uses all of it.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from analysis.dem import decks
from analysis.dem.contact import time_step
from analysis.scenes import Case

MODEL_FILE = Path(__file__).resolve().parents[2] / "bench" / "results" / "cost_model.json"
REGENERATE = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 results/cost_model.json"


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
    return model


MODEL = load_model()
ATOMS_PER_D2 = MODEL["atoms"]["per_d2"]
ATOMS_PER_D_WIDTH = MODEL["atoms"]["per_d_width"]
CPU_PER_ATOM_STEP = MODEL["flow"]["cpu_per_atom_step_s"]             # [s]
CPU_PER_ATOM_STEP_PER_DT = MODEL["flow"]["cpu_per_atom_step_per_dt"]  # [s per atom-step per s of time step]
CPU_OVERHEAD_S = MODEL["flow"]["overhead_s"]
PAIR_STYLE_COST = dict(MODEL["flow"]["pair_style_factor"])          # CPU relative to pair_style granular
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


def predict_cpu_seconds(h_d: float, width_d: float, duration_s: float, E: float, dt_factor: float,
                        d: float = 0.1, rho_p: float = 2500.0, pair_style: str = "granular") -> float:
    """CPU seconds (one core) of ``duration_s`` of flow of an h_d x width_d layer.

    For an acceleration run whose duration is a fixed multiple of the time scale
    T ~ h^{3/2}, cpu ~ h^{5/2} W.  With MPI ranks the CPU stays about the same or
    grows (wall ~ cpu / ranks at best).
    """
    for name, value in (("h_d", h_d), ("width_d", width_d), ("duration_s", duration_s), ("E", E),
                        ("dt_factor", dt_factor), ("d", d), ("rho_p", rho_p)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value!r}")
    if pair_style not in PAIR_STYLE_COST:
        raise ValueError(f"pair_style must be one of {sorted(PAIR_STYLE_COST)} (the styles measured in "
                         f"{MODEL_FILE.name}), got {pair_style!r}")
    dt = time_step(dt_factor, E, d, rho_p)
    steps = math.ceil(duration_s / dt)
    per_atom_step = (CPU_PER_ATOM_STEP + CPU_PER_ATOM_STEP_PER_DT * dt) * PAIR_STYLE_COST[pair_style]
    return per_atom_step * predicted_atoms(h_d, width_d) * steps + CPU_OVERHEAD_S


def predict_settle_cpu_seconds(h_d: float, width_d: float, E: float, dt_factor: float, d: float = 0.1,
                               rho_p: float = 2500.0, pair_style: str = "granular") -> float:
    """Typical CPU seconds of settling an h_d x width_d packing (the fitted settle duration)."""
    seconds = (SETTLE_S0 + SETTLE_S_PER_D2 * h_d**2) * (E / SETTLE_E_REF) ** SETTLE_E_EXPONENT
    return predict_cpu_seconds(h_d, width_d, max(seconds, 0.1), E, dt_factor, d, rho_p, pair_style)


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
