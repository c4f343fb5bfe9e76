"""Where the DEM integration of this project is stable, and config checks against it.

Everything here is *measured* on this project's decks by the benchmark suite's
stability study and written to ``bench/results/stability_map.json``; its copy
``analysis/dem/data/stability_map.json`` (package data, so an installed package has it) is what
this module reads at import.  One command rebuilds the bench's copy when its inputs changed and
copies it into the package (``REGENERATE``; the two copies are kept equal by
tests/test_package_data.py; docs/performance.md section 3):

* :data:`STABILITY_MAP` - for each stiffness E and thickness h, the largest time-step
  factor that passed every criterion (no lost atoms, no NaN, the layer settles,
  kinetic energy decays on the flat plane) and the smallest that failed one of them;
  the JSON says for every cell whether it was re-measured or comes from an earlier scan.
* :func:`max_stable_dt_factor` - the boundary as a function of E and h.
* :func:`predicted_max_overlap_d` - the largest grain overlap of a run (a separate
  criterion), a power law of the load fitted to the measured runs.
* :func:`check_numerics` - the list of problems of a fidelity (empty when the
  setting lies inside the measured stable region); :func:`check_cases` /
  :func:`validate_runs` refuse a non-empty list unless ``allow_unstable: true``.

``dt_factor`` is the time step in units of the paper's 0.1 d sqrt(rho_p/E)
(:func:`analysis.dem.contact.time_step`), so the Rayleigh step and the Hertz
contact time scale the same way with E up to a weak power: the boundary depends
on E and h only through the dimensionless load Pi = rho_p g h / E (h in metres).
The CPU cost model is :mod:`analysis.dem.cost`.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from analysis.scenes import refuse_or_warn

G = 9.81
RAYLEIGH_DT_FACTOR = 21.6  # Rayleigh step of the smallest grain (0.8 d, nu = 0.235) / paper step
MAP_FILE = Path(__file__).resolve().parent / "data" / "stability_map.json"  # package data
REGENERATE = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 ../analysis/dem/data/stability_map.json"


def load_map(path=MAP_FILE) -> dict:
    """The measured map (``stability_map.json``); a clear error if it is missing or incomplete."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: the measured stability map is missing; regenerate it with "
                                f"`{REGENERATE}` (bench/README.md)")
    smap = json.loads(path.read_text())
    for key in ("cells", "blowups", "overlap"):
        if key not in smap:
            raise KeyError(f"{path}: '{key}' missing; regenerate it with `{REGENERATE}`")
    for key in ("pi_ref", "a_typical", "a_envelope", "exponent"):
        if key not in smap["overlap"]:
            raise KeyError(f"{path}: 'overlap.{key}' missing; regenerate it with `{REGENERATE}`")
    if not any(c["largest_stable_dt_factor"] for c in smap["cells"]):
        raise ValueError(f"{path}: no cell has a largest stable time step; regenerate it with `{REGENERATE}`")
    return smap


MAP = load_map()
# (E [Pa], h_d) -> (largest stable dt_factor, smallest unstable dt_factor or inf, criterion that failed there)
STABILITY_MAP: dict[tuple[float, float], tuple[float, float, str]] = {
    (c["E"], c["h_d"]): (c["largest_stable_dt_factor"],
                         c["smallest_unstable_dt_factor"] if c["smallest_unstable_dt_factor"] else math.inf,
                         c["criterion"] or "")
    for c in MAP["cells"] if c["largest_stable_dt_factor"]
}
# (E, dt_factor, h_d) of the runs that lost atoms: well outside the stable region.
MEASURED_UNSTABLE = [(b["E"], b["dt_factor"], b["h_d"]) for b in MAP["blowups"]]
# Largest overlap [d] of a run at a stable time step: OVERLAP_A_TYPICAL (Pi / PI_REF)^OVERLAP_EXPONENT
# is the log-log least-squares fit (about half the runs above it), OVERLAP_A the upper envelope.
PI_REF = MAP["overlap"]["pi_ref"]  # load of a 24 d layer of d = 0.1 m grains at E = 1.31e10 Pa
OVERLAP_A = MAP["overlap"]["a_envelope"]
OVERLAP_A_TYPICAL = MAP["overlap"]["a_typical"]
OVERLAP_EXPONENT = MAP["overlap"]["exponent"]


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


def max_stable_dt_factor(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0, g: float = G) -> float:
    """Largest dt_factor inside the measured stable region for stiffness E and thickness h_d.

    Log-log interpolation in the load between cells, never extrapolated upwards
    (below the smallest measured load it stays at the value measured there).
    """
    pi = load(E, h_d, d, rho_p, g)
    pts = _boundary_points()
    if pi <= pts[0][0]:
        return float(pts[0][1])
    if pi >= pts[-1][0]:
        return float(pts[-1][1])
    for p, v in pts:  # at a measured cell: its value exactly (no round trip through log/exp)
        if math.isclose(pi, p, rel_tol=1e-12):
            return float(v)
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


def predicted_max_overlap_d(E: float, h_d: float, d: float = 0.1, rho_p: float = 2500.0, g: float = G,
                            bound: str = "typical") -> float:
    """Largest grain overlap [d] of a run (settling + flow) at a stable time step.

    ``bound="typical"``: the fit through the measurements; ``"envelope"``: above all of them.
    """
    a = {"typical": OVERLAP_A_TYPICAL, "envelope": OVERLAP_A}[bound]
    return a * (load(E, h_d, d, rho_p, g) / PI_REF) ** OVERLAP_EXPONENT


def min_E_for_overlap(h_d: float, max_overlap_d: float, d: float = 0.1, rho_p: float = 2500.0, g: float = G,
                      bound: str = "typical") -> float:
    """Softest E [Pa] whose predicted largest overlap stays below ``max_overlap_d``."""
    a = {"typical": OVERLAP_A_TYPICAL, "envelope": OVERLAP_A}[bound]
    pi_max = PI_REF * (max_overlap_d / a) ** (1.0 / OVERLAP_EXPONENT)
    return rho_p * g * h_d * d / pi_max


def check_numerics(E: float, dt_factor: float, h_d: float, max_overlap_d: float, d: float = 0.1,
                   rho_p: float = 2500.0, g: float = G) -> list[str]:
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
    (E_soft, h_soft) = max(STABILITY_MAP, key=lambda key: load(*key))
    pi_max = load(E_soft, h_soft)
    if load(E, h_d, d, rho_p, g) > pi_max * 1.0001:
        problems.append(
            f"E = {E:.3g} Pa with h = {h_d:g} d is outside the measured stability map (load rho_p g h / E = "
            f"{load(E, h_d, d, rho_p, g):.3g} > {pi_max:.3g}, i.e. softer than {E_soft:.3g} Pa at {h_soft:g} d); raise E")
    dt_max = max_stable_dt_factor(E, h_d, d, rho_p, g)
    if dt_factor > dt_max:
        problems.append(
            f"dt_factor = {dt_factor:g} exceeds the largest stable time step measured for E = {E:.3g} Pa and "
            f"h = {h_d:g} d (dt_factor <= {dt_max:.3g}; beyond it grains are lost, energy grows or the "
            f"layer does not settle: see analysis/dem/data/stability_map.json); lower dt_factor"
        )
    overlap = predicted_max_overlap_d(E, h_d, d, rho_p, g=g)
    if overlap > max_overlap_d:
        problems.append(
            f"E = {E:.3g} Pa is too soft for an h = {h_d:g} d layer: the largest grain overlap is expected "
            f"to reach {overlap:.3f} d > max_overlap_d = {max_overlap_d:g}; raise E to at least "
            f"{min_E_for_overlap(h_d, max_overlap_d, d, rho_p, g=g):.3g} Pa (safe: "
            f"{min_E_for_overlap(h_d, max_overlap_d, d, rho_p, g=g, bound='envelope'):.3g} Pa) or thin the layer"
        )
    return problems


def check_cases(config: dict, cases) -> list[str]:
    """Refuse numerical settings outside the measured stable region.

    Returns the problems found; raises ValueError naming the scene, fidelity and
    offending values unless ``allow_unstable: true``, in which case it warns loudly.
    """
    problems: list[str] = []
    seen = set()
    for case in cases:
        # the load rho_p g h / E decides stability: d and g are swept per scene like h
        key = (case.scene, case.fidelity, case.h_d, case.material["d"], case.material["g"])
        if key in seen:
            continue
        seen.add(key)
        num = case.numerics
        for text in check_numerics(num["E"], num["dt_factor"], case.h_d, num["max_overlap_d"],
                                   d=case.material["d"], rho_p=case.material["rho_p"], g=case.material["g"]):
            where = f"h_d = {case.h_d:g}"
            where += "".join(f", {k} = {case.material[k]:g}" for k in ("d", "g") if case.material[k] != config.get("material", {}).get(k, case.material[k]))
            problems.append(f"scenes.{case.scene} (fidelity '{case.fidelity}', {where}): {text}")
    return refuse_or_warn(config, problems, "numerical settings outside the measured stable region", "",
                          "allow_unstable")


def validate_runs(config: dict) -> dict:
    """:func:`analysis.scenes.validate_config` (schema, semantics), then :func:`check_cases`
    and the cost check (:func:`analysis.dem.budget.check_budget`): everything the workflow
    refuses before it runs."""
    from analysis.dem.budget import check_budget
    from analysis.scenes import cases_from_config, validate_config as validate_scenes

    config = validate_scenes(config)
    cases = cases_from_config(config)
    check_cases(config, cases)
    check_budget(config, cases)
    return config
