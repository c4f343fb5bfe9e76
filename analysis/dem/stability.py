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
# Measured map (bench/stability_scan.py -> bench/results/stability_boundary.csv;
# width 16 d, settle <= 25 s, 2 s on a 24 deg slope, 3 s on the flat plane).
# (E [Pa], h_d) -> (largest stable dt_factor, smallest unstable dt_factor, criterion that failed there)
# "settle" = kinetic energy stopped decaying while settling (numerical heating);
# "lost_atoms" = grains left the box.  KE growth on the flat plane and NaN never
# came first: the settled, static layer is the most sensitive state.
# ---------------------------------------------------------------------------
STABILITY_MAP: dict[tuple[float, float], tuple[float, float, str]] = {
    (1.31e8, 6): (45, 90, "lost_atoms"),   # 60: still settling after 25 s (inconclusive)
    (1.31e8, 24): (30, 45, "settle"),
    (1.31e8, 48): (5, 45, "lost_atoms"),   # 10-30: still settling after 25 s (inconclusive)
    (1.31e9, 6): (60, 90, "settle"),
    (1.31e9, 24): (45, 60, "settle"),
    (1.31e9, 48): (45, 60, "lost_atoms"),
    (1.31e10, 6): (120, 180, "lost_atoms"),
    (1.31e10, 24): (60, 90, "settle"),
    (1.31e10, 48): (60, 90, "lost_atoms"),
}
# Points that blew up (lost atoms) in the scan: well outside the stable region.
MEASURED_UNSTABLE = [(1.31e10, 180, 6), (1.31e10, 120, 24), (1.31e10, 90, 48), (1.31e9, 120, 6),
                     (1.31e9, 90, 24), (1.31e9, 60, 48), (1.31e8, 90, 6), (1.31e8, 60, 24), (1.31e8, 45, 48)]

# The cells collapse onto one curve of the load Pi = rho_p g h / E (cells of equal
# Pi from different E and h agree), so the boundary is a function of Pi: the
# measured largest stable dt_factor, interpolated log-log between cells and
# never extrapolated upwards (below the smallest measured Pi it stays at the
# value measured there).  A power-law summary through the bracket mid-points:
# dt_max ~ 95 (Pi / PI_REF)^-0.26 (bench/fit_stability.py).
PI_REF = 2500.0 * G * 24 * 0.1 / PAPER_E  # 24 d layer of d = 0.1 m grains at the paper's E

# Largest overlap [d] of one run (settling + flow) at stable time steps:
# OVERLAP_A_TYPICAL (Pi / PI_REF)^OVERLAP_EXPONENT is the log-log least-squares fit of 166
# runs (stability scan + trade-off runs; half the runs lie above it), OVERLAP_A the
# upper envelope (every run below).  check_numerics refuses a setting whose *typical*
# largest overlap exceeds max_overlap_d (it would usually fail the post-run check); a
# setting between the two may fail it now and then (e.g. 24 d at 1.31e9 Pa: typical
# 4.0 % d, envelope 5.9 % d, measured 3.2-5.6 % d).
OVERLAP_A = 0.0169
OVERLAP_A_TYPICAL = 0.0115
OVERLAP_EXPONENT = 0.54

# CPU cost of the flow stage (serial lmp, one core of an "Intel(R) Xeon(R) Processor"):
# atoms = ATOMS_PER_D2 * h_d * W_d + ATOMS_PER_D_WIDTH * W_d   (bench/scaling.py, exact to 1 %)
# cpu   = (CPU_PER_ATOM_STEP + CPU_PER_ATOM_STEP_PER_DT * dt) * atoms * steps + CPU_OVERHEAD_S
# The dt term is the neighbour-list rebuilds (grains cross the skin in fewer steps
# when dt is larger).  Fit to 62 flow runs (E 6.5e8-1.31e10 Pa, dt_factor 1-80,
# h 12-48 d, W 24-96 d): measured/predicted within 0.90-1.39 (bench/results/runs).
ATOMS_PER_D2 = 1.005
ATOMS_PER_D_WIDTH = 1.0
CPU_PER_ATOM_STEP = 1.22e-7        # [s]
CPU_PER_ATOM_STEP_PER_DT = 1.26e-4  # [s per atom-step per second of time step]
CPU_OVERHEAD_S = 0.5
# gran/hertz/history costs this fraction of granular hertz/material+mindlin (same physics:
# docs/contact_model.md); measured 4.4 s vs 7.5 s of flow, 24 d x 48 d, E 1.31e10, dt_factor 40.
PAIR_STYLE_COST = {"granular": 1.0, "gran/hertz/history": 0.59}
# Settling lasts about SETTLE_S0 + SETTLE_S_PER_D2 * h_d**2 seconds of simulated time
# (measured 1.7 s at 12 d, 2.1-2.6 s at 24 d, 5.4-7.9 s at 48 d).
SETTLE_S0 = 1.2
SETTLE_S_PER_D2 = 0.0025
# Measured flow-stage CPU [s] (h_d, width_d, duration_s, E, dt_factor, cpu_s), used by the tests.
MEASURED_CPU = [
    (24, 48, 8.0, 1.31e10, 1, 243.0),     # reference, 3 seeds: 242.7-243.5 s
    (24, 48, 8.0, 1.31e10, 10, 26.4),
    (24, 48, 8.0, 1.31e10, 40, 7.5),
]


def load(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0, g: float = G) -> float:
    """Dimensionless load Pi = rho_p g h / E at the base of an h_d-thick layer."""
    return rho_p * g * h_d * d / E


def _boundary_points() -> list[tuple[float, float]]:
    """(Pi, largest stable dt_factor) of the measured cells, Pi ascending, made non-increasing."""
    pts = sorted((load(E, h), lo) for (E, h), (lo, _hi, _why) in STABILITY_MAP.items())
    out, running = [], math.inf
    for pi, lo in pts:
        running = min(running, lo)
        out.append((pi, running))
    return out


def max_stable_dt_factor(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """Largest dt_factor inside the measured stable region for stiffness E and thickness h_d."""
    pi = load(E, h_d, d, rho_p)
    pts = _boundary_points()
    if pi <= pts[0][0]:
        return float(pts[0][1])
    if pi >= pts[-1][0]:
        return float(pts[-1][1])
    x = [math.log(p) for p, _ in pts]
    y = [math.log(v) for _, v in pts]
    lx = math.log(pi)
    for i in range(len(x) - 1):
        if x[i] <= lx <= x[i + 1]:
            if x[i + 1] == x[i]:
                return float(math.exp(min(y[i], y[i + 1])))
            f = (lx - x[i]) / (x[i + 1] - x[i])
            return float(math.exp(y[i] + f * (y[i + 1] - y[i])))
    raise AssertionError("unreachable")


def predicted_max_overlap_d(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0,
                            bound: str = "typical") -> float:
    """Largest grain overlap [d] of a run (settling + flow) at a stable time step.

    ``bound="typical"``: the fit through the measurements; ``"envelope"``: above all of them.
    """
    a = {"typical": OVERLAP_A_TYPICAL, "envelope": OVERLAP_A}[bound]
    return a * (load(E, h_d, d, rho_p) / PI_REF) ** OVERLAP_EXPONENT


def min_E_for_overlap(h_d: float, max_overlap_d: float, d: float = 0.1, rho_p: float = 2500.0,
                      bound: str = "typical") -> float:
    """Softest E [Pa] whose predicted largest overlap stays below ``max_overlap_d``."""
    a = {"typical": OVERLAP_A_TYPICAL, "envelope": OVERLAP_A}[bound]
    pi_max = PI_REF * (max_overlap_d / a) ** (1.0 / OVERLAP_EXPONENT)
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
    pi_max = max(load(E_, h_) for (E_, h_) in STABILITY_MAP)
    if load(E, h_d, d, rho_p) > pi_max * 1.0001:
        problems.append(
            f"E = {E:.3g} Pa with h = {h_d:g} d is outside the measured stability map (load rho_p g h / E = "
            f"{load(E, h_d, d, rho_p):.3g} > {pi_max:.3g}, i.e. softer than 1.31e8 Pa at 48 d); raise E")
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
            f"{min_E_for_overlap(h_d, max_overlap_d, d, rho_p):.3g} Pa (safe: "
            f"{min_E_for_overlap(h_d, max_overlap_d, d, rho_p, bound='envelope'):.3g} Pa) or thin the layer"
        )
    return problems


def paper_time_step(E: float, d: float = 0.1, rho_p: float = 2500.0) -> float:
    """0.1 d sqrt(rho_p / E) [s] (paper, section 2.1)."""
    return 0.1 * d * math.sqrt(rho_p / E)


def predicted_atoms(h_d: float, width_d: float) -> float:
    """Grains (flowing + base) of a settled h_d x width_d layer (fit of bench/scaling.py)."""
    return ATOMS_PER_D2 * h_d * width_d + ATOMS_PER_D_WIDTH * width_d


def predict_cpu_seconds(h_d: float, width_d: float, duration_s: float, E: float, dt_factor: float,
                        d: float = 0.1, rho_p: float = 2500.0, pair_style: str = "granular") -> float:
    """CPU seconds (one core) of ``duration_s`` of flow of an h_d x width_d layer.

    cpu = (CPU_PER_ATOM_STEP + CPU_PER_ATOM_STEP_PER_DT dt) atoms steps + CPU_OVERHEAD_S
    with atoms = ATOMS_PER_D2 h W + ATOMS_PER_D_WIDTH W, steps = duration / dt and
    dt = dt_factor 0.1 d sqrt(rho_p/E).  For an acceleration run whose duration
    is a fixed multiple of the time scale T ~ h^{3/2}, cpu ~ h^{5/2} W.  With MPI
    ranks the CPU stays about the same or grows (wall ~ cpu / ranks at best):
    for SLURM's ``runtime`` use this / ranks plus margin.
    """
    for name, value in (("h_d", h_d), ("width_d", width_d), ("duration_s", duration_s), ("E", E),
                        ("dt_factor", dt_factor), ("d", d), ("rho_p", rho_p)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value!r}")
    if pair_style not in PAIR_STYLE_COST:
        raise ValueError(f"pair_style must be one of {sorted(PAIR_STYLE_COST)}, got {pair_style!r}")
    dt = dt_factor * paper_time_step(E, d, rho_p)
    steps = math.ceil(duration_s / dt)
    per_atom_step = (CPU_PER_ATOM_STEP + CPU_PER_ATOM_STEP_PER_DT * dt) * PAIR_STYLE_COST[pair_style]
    return per_atom_step * predicted_atoms(h_d, width_d) * steps + CPU_OVERHEAD_S


def predict_settle_cpu_seconds(h_d: float, width_d: float, E: float, dt_factor: float, d: float = 0.1,
                               rho_p: float = 2500.0, pair_style: str = "granular") -> float:
    """Typical CPU seconds of settling an h_d x width_d packing (upper bound: 30 s + fall time)."""
    return predict_cpu_seconds(h_d, width_d, SETTLE_S0 + SETTLE_S_PER_D2 * h_d**2, E, dt_factor, d, rho_p, pair_style)


def check_cases(config: dict, cases) -> list[str]:
    """Refuse numerical settings outside the measured stable region (analysis.dem.stability).

    Returns the problems found; raises ValueError naming the scene, fidelity and
    offending values unless ``allow_unstable: true``, in which case it warns loudly.
    """
    import sys
    import warnings

    problems: list[str] = []
    seen = set()
    for case in cases:
        key = (case.scene, case.fidelity, case.h_d)
        if key in seen:
            continue
        seen.add(key)
        num = case.numerics
        for text in check_numerics(num["E"], num["dt_factor"], case.h_d, num["max_overlap_d"],
                                   d=case.material["d"], rho_p=case.material["rho_p"]):
            problems.append(f"scenes.{case.scene} (fidelity '{case.fidelity}', h_d = {case.h_d:g}): {text}")
    if problems and not config.get("allow_unstable", False):
        raise ValueError("numerical settings outside the measured stable region:\n  - "
                         + "\n  - ".join(problems)
                         + "\n(set allow_unstable: true to run them anyway, with a warning)")
    for text in problems:
        message = f"WARNING (allow_unstable: true): {text}"
        warnings.warn(message, stacklevel=2)
        print(message, file=sys.stderr)
    return problems


def validate_config(config: dict) -> dict:
    """:func:`analysis.scenes.validate_config` (schema, semantics), then :func:`check_cases`."""
    from analysis.scenes import cases_from_config, validate_config as validate_scenes

    config = validate_scenes(config)
    check_cases(config, cases_from_config(config))
    return config
