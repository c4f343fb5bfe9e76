"""Finite slides at two time steps: the fast fidelity against the paper's numerics, paired by seed.

The slides of one (H_d, theta, thickness_ratio) and seed in two scenes of different time step
(``config/slide_exact.yaml``: scene ``volume`` at dt_factor 40, gran/hertz/history, beside
``volume_exact`` at dt_factor 1, pair_style granular) start from the same lattice and diameters
(``analysis.dem.slide.slope_packing`` is deterministic in the seed); each is settled and run in its
own deck.  For every such pair set the paired difference fine minus coarse of the deposit's
quantities (:data:`QUANTITIES`, :func:`analysis.science.slide.read_case`'s rows; dt from the
deposit's ``dt`` attribute) is the mean over the pairs with its 95 % Student-t interval on n - 1
degrees of freedom, and relative to the coarse mean (:mod:`analysis.science.fidelity`).
"""
from __future__ import annotations

from analysis.science import fidelity
from analysis.science.tables import plus_minus

KEYS = ("H_d", "theta", "thickness_ratio")
QUANTITIES = {"L_com_d": "L_COM [d]", "R_f_d": "R_f [d]", "toe_d": "toe [d]", "L_d": "runout L [d]",
              "heim_ratio": "H/L", "alpha_fit_deg": "α [°]", "alpha_bed_deg": "α_bed [°]",
              "stop_time": "stop time [s]", "max_overlap_d_measured": "largest overlap [d]"}
TITLE = "Finite slides: fidelity, the same slides at two time steps"


def fidelity_comparison(rows: list[dict]) -> list[dict]:
    """Slides of the same (H_d, theta, thickness_ratio, seed) in scenes of different ``dt``: one row per
    pair set (``analysis.science.fidelity.paired_comparison``'s columns for :data:`QUANTITIES`)."""
    return fidelity.paired_comparison(rows, KEYS, QUANTITIES)


def pair_set_label(r: dict) -> str:
    """The key of a pair set as text: 'θ = 30°, H = 24 d, h/H = 0.25'."""
    return f"θ = {r['theta']:g}°, H = {r['H_d']:g} d, h/H = {r['thickness_ratio']:g}"


def summary_lines(comparisons: list[dict]) -> list[str]:
    """The summary's "Fidelity" lines, one per pair set (none without pairs)."""
    out = []
    for c in comparisons:
        diffs = ", ".join(f"{label} {plus_minus(c[f'{q}_diff'], c[f'{q}_diff_ci'])}" for q, label in QUANTITIES.items())
        out.append(f"- Fidelity, {pair_set_label(c)}: {c['fine']} (dt = {c['dt_fine']:.3g} s) minus {c['coarse']} "
                   f"(dt = {c['dt_coarse']:.3g} s), paired by seed ({c['n_pairs']} pairs, 95 % Student-t interval "
                   f"on n − 1 dof): {diffs}; per quantity, relative to the coarse mean and with its verdict in "
                   "fidelity.md.")
    return out


def write(rows: list[dict], csv_path, md_path) -> list[dict]:
    """fidelity.csv and fidelity.md of the slide summary (a header and "no pairs" without pair sets);
    returns the pair sets."""
    comparisons = fidelity_comparison(rows)
    fidelity.write_fidelity(comparisons, KEYS, QUANTITIES, pair_set_label, csv_path, md_path, TITLE)
    return comparisons
