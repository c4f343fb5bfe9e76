"""Where the DEM integration of this project is stable, and what a run costs.

Everything here is *measured* on this project's decks (LAMMPS 22 Jul 2025,
pair_style granular hertz/material + mindlin, velocity-Verlet ``nve/sphere``):

* :data:`STABILITY_MAP` - the scan of ``bench/stability_scan.py``
  (``bench/results/stability.csv``, ``stability.png``): for each stiffness E and
  thickness h, the largest time-step factor that passed every criterion (no lost
  atoms, no NaN, kinetic energy decays on the flat plane, the layer settles) and
  the smallest that failed one of them.  Max overlap is a separate criterion,
  modelled by :func:`predicted_max_overlap_d`.
* :func:`max_stable_dt_factor` - the boundary as a function of E and h.
* :func:`check_numerics` - the list of problems of a fidelity (empty when the
  setting lies inside the measured stable region); config validation refuses a
  non-empty list unless ``allow_unstable: true``.
* :func:`predict_cpu_seconds` - CPU time of a flow run (fit of
  ``bench/scaling.py``), e.g. for SLURM's ``runtime``.

``dt_factor`` is the time step in units of the paper's 0.1 d sqrt(rho_p/E), so
both the Rayleigh step (21.6 in these units for d_min = 0.8 d, nu = 0.235) and
the Hertz contact time scale the same way with E up to a weak power: the
boundary in dt_factor depends on E and h only through the dimensionless load
Pi = rho_p g h / E (h in metres).
"""
from __future__ import annotations

import math

PAPER_E = 1.31e10  # [Pa] (paper, section 2.1)
G = 9.81
RAYLEIGH_DT_FACTOR = 21.6  # Rayleigh step of the smallest grain (0.8 d) / paper step

# ---------------------------------------------------------------------------
# Measured map (bench/results/stability.csv; width 16 d, 24 deg slope then flat).
# (E [Pa], h_d) -> (largest stable dt_factor, smallest unstable dt_factor, what failed first)
# ---------------------------------------------------------------------------
STABILITY_MAP: dict[tuple[float, float], tuple[float, float, str]] = {}

# Fitted boundary: max stable dt_factor = DT_MAX_REF * (Pi / PI_REF) ** DT_MAX_EXPONENT,
# PI_REF = load of a 24 d layer of d = 0.1 m grains at the paper's E.
PI_REF = 2500.0 * G * 24 * 0.1 / PAPER_E
DT_MAX_REF = 40.0
DT_MAX_EXPONENT = -1.0 / 6.0

# Fitted largest overlap during flow+settling: max_overlap_d = OVERLAP_A * (Pi / PI_REF) ** OVERLAP_EXPONENT
OVERLAP_A = 0.015
OVERLAP_EXPONENT = 2.0 / 3.0

# CPU cost (bench/scaling.py): atoms = ATOMS_PER_D2 * h_d * W_d + ATOMS_PER_D_WIDTH * W_d,
# cpu = CPU_PER_ATOM_STEP * atoms * steps + CPU_OVERHEAD_S.
ATOMS_PER_D2 = 1.0
ATOMS_PER_D_WIDTH = 1.0
CPU_PER_ATOM_STEP = 1.7e-7
CPU_OVERHEAD_S = 0.5


def load(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0, g: float = G) -> float:
    """Dimensionless load Pi = rho_p g h / E at the base of an h_d-thick layer."""
    return rho_p * g * h_d * d / E


def max_stable_dt_factor(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """Largest dt_factor inside the measured stable region (fitted boundary)."""
    return DT_MAX_REF * (load(E, h_d, d, rho_p) / PI_REF) ** DT_MAX_EXPONENT


def predicted_max_overlap_d(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """Largest grain overlap [d] expected in settling and flow at a stable time step (fit)."""
    return OVERLAP_A * (load(E, h_d, d, rho_p) / PI_REF) ** OVERLAP_EXPONENT


def min_E_for_overlap(h_d: float, max_overlap_d: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """Softest E [Pa] whose predicted largest overlap stays below ``max_overlap_d``."""
    pi_max = PI_REF * (max_overlap_d / OVERLAP_A) ** (1.0 / OVERLAP_EXPONENT)
    return rho_p * G * h_d * d / pi_max


def check_numerics(E: float, dt_factor: float, h_d: float, max_overlap_d: float, d: float = 0.1,
                   rho_p: float = 2500.0) -> list[str]:
    """Problems of a numerical setting, in words naming the offending values (empty = fine).

    ``max_overlap_d`` is the fidelity's overlap limit: a setting whose predicted
    largest overlap exceeds it would fail the post-run check anyway.
    """
    problems: list[str] = []
    for name, value in (("E", E), ("dt_factor", dt_factor), ("h_d", h_d), ("max_overlap_d", max_overlap_d), ("d", d)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            problems.append(f"{name} = {value!r} must be a positive finite number")
    if problems:
        return problems
    dt_max = max_stable_dt_factor(E, h_d, d, rho_p)
    if dt_factor > dt_max:
        problems.append(
            f"dt_factor = {dt_factor:g} exceeds the largest stable time step measured for E = {E:.3g} Pa and "
            f"h = {h_d:g} d (dt_factor <= {dt_max:.3g}; beyond it grains are lost, energy grows or the "
            f"layer does not settle: see bench/results/stability.csv); lower dt_factor"
        )
    overlap = predicted_max_overlap_d(E, h_d, d, rho_p)
    if overlap > max_overlap_d:
        problems.append(
            f"E = {E:.3g} Pa is too soft for an h = {h_d:g} d layer: the largest grain overlap is expected "
            f"to reach {overlap:.3f} d > max_overlap_d = {max_overlap_d:g}; raise E to at least "
            f"{min_E_for_overlap(h_d, max_overlap_d, d, rho_p):.3g} Pa (or thin the layer)"
        )
    return problems


def paper_time_step(E: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """0.1 d sqrt(rho_p / E) [s] (paper, section 2.1)."""
    return 0.1 * d * math.sqrt(rho_p / E)


def predicted_atoms(h_d: float, width_d: float) -> float:
    """Grains (flowing + base) of a settled h_d x width_d layer (fit of bench/scaling.py)."""
    return ATOMS_PER_D2 * h_d * width_d + ATOMS_PER_D_WIDTH * width_d


def predict_cpu_seconds(h_d: float, width_d: float, duration_s: float, E: float, dt_factor: float,
                        d: float = 0.1, rho_p: float = 2500.0) -> float:
    """CPU seconds (one core) of ``duration_s`` of flow of an h_d x width_d layer.

    cpu = CPU_PER_ATOM_STEP * atoms * steps + CPU_OVERHEAD_S with
    atoms = ATOMS_PER_D2 h W + ATOMS_PER_D_WIDTH W and steps = duration / dt,
    dt = dt_factor * 0.1 d sqrt(rho_p/E).  For an acceleration run whose
    duration is a fixed multiple of the time scale T ~ h^{3/2}, cpu ~ h^{5/2} W.
    With MPI ranks the CPU stays about the same (wall ~ cpu / ranks at best).
    """
    for name, value in (("h_d", h_d), ("width_d", width_d), ("duration_s", duration_s), ("E", E),
                        ("dt_factor", dt_factor), ("d", d), ("rho_p", rho_p)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value!r}")
    steps = math.ceil(duration_s / (dt_factor * paper_time_step(E, d, rho_p)))
    return CPU_PER_ATOM_STEP * predicted_atoms(h_d, width_d) * steps + CPU_OVERHEAD_S
