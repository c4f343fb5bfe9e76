"""The paper's claims, one row each: what Parez & Aharonov (2015) say, what the DEM ensemble measures.

Every row is computed from the science tables of a run (Figure 3 ensemble, Figure 5 per case) and
the deceleration scene's profiles; nothing is typed in.  Verdicts compare a measured value with
the claim at 2 standard errors (``VERDICT_Z``): "consistent" (the claim lies within 2 sem),
"differs" (it lies outside), "not resolved" (fewer than two seeds or too few points to fit).

Claims (section and equation of the paper):

* ``v_inf ~ h^{3/2}`` (Eq. 8, steady flow velocity; Fig. 3): exponent of a weighted power-law
  fit of the seed-mean fitted plateau velocity against h, at one angle.
* ``T ~ h^{3/2}`` (Eq. 8, acceleration time; Fig. 3): the same for the fitted time scale.
* ``eps independent of h for h > h_thr`` (Eq. 14): DEM exit energy of the thickest layer over that
  of the thinnest, at the same angle and H_COM.
* ``Lbar_COM <= Eq. 19`` (Eq. 19, the braking distance at mu = mu0 is the longest possible):
  DEM flat distance over Eq. 19 of the DEM exit energy, for the high-energy half of the points.
* ``L_COM -> H_COM/mu0 for h >> h_thr`` (Eq. 20): total horizontal COM runout
  L_COM = H_COM/tan(theta) + Lbar_COM over H_COM/mu0 for the points with h/h_thr >= ``THICK``.
* ``v_max <= Eq. 25``: peak slope v_COM over Eq. 25 (one-mode prefactor 1.25), every point.
* creeping layer on the flat plane (Fig. 4): DEM velocity in the depth range Eq. 16 has already
  locked, as a fraction of the DEM surface velocity, at the latest profile time with a locked zone.
"""
from __future__ import annotations

import csv
import math
from collections import defaultdict

import numpy as np

import theory
from analysis.science import compare
from analysis.science.ensemble import mean_sem, weighted_line

VERDICT_Z = 2.0
THICK = 3.0  # h/h_thr above which a point counts as "h >> h_thr" (Eq. 20's thick branch)
PAPER_EXPONENT = 1.5
CREEP_MIN_LOCKED = 0.1  # the locked zone must cover at least this fraction of h_flow


def _read_csv(path) -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


def _num(row, key) -> float:
    v = row.get(key, "")
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def power_law_exponent(x, y, y_sem) -> dict:
    """Weighted least-squares fit of ln y = a + b ln x; ``b``, its standard error ``b_se``, chi2/dof.

    Weights 1/sigma_ln^2 with sigma_ln = sem/y.  With dof > 0 the standard error is scaled by
    sqrt(chi2/dof) when that exceeds 1 (scatter beyond the error bars widens it, never narrows it).
    Points without a finite sem give ``b_se`` = NaN (not resolved).
    """
    x, y, s = (np.asarray(a, float) for a in (x, y, y_sem))
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    x, y, s = x[ok], y[ok], s[ok]
    nan = float("nan")
    if x.size < 2:
        return {"b": nan, "b_se": nan, "chi2_dof": nan, "n": int(x.size)}
    lx, ly = np.log(x), np.log(y)
    if not np.all(np.isfinite(s) & (s > 0)):
        coef = weighted_line(lx, ly, np.ones_like(lx))[0]
        return {"b": float(coef[1]), "b_se": nan, "chi2_dof": nan, "n": int(x.size)}
    coef, cov, chi2, dof = weighted_line(lx, ly, (y / s) ** 2)
    chi2_dof = chi2 / dof if dof > 0 else nan
    scale = math.sqrt(max(1.0, chi2_dof)) if dof > 0 else 1.0
    return {"b": float(coef[1]), "b_se": float(math.sqrt(cov[1, 1]) * scale), "chi2_dof": chi2_dof,
            "n": int(x.size)}


def verdict(value, sem, claim, kind="equal") -> str:
    """'consistent' / 'differs' / 'not resolved' for value +- sem against the claim.

    kind 'equal': |value - claim| <= z sem; kind 'at_most': value - z sem <= claim (a bound that holds
    unless the value is resolved above it).
    """
    if not (math.isfinite(value) and math.isfinite(sem)):
        return "not resolved"
    if kind == "at_most":
        return "consistent" if value - VERDICT_Z * sem <= claim else "differs"
    return "consistent" if abs(value - claim) <= VERDICT_Z * sem else "differs"


def _ratio_sem(a, a_sem, b, b_sem) -> tuple[float, float]:
    r = a / b
    return r, abs(r) * math.sqrt((a_sem / a) ** 2 + (b_sem / b) ** 2)


def _row(claim, paper, equation, measure, value, sem, n, verdict_text, source):
    return {"claim": claim, "paper_says": paper, "equation": equation, "we_measure": measure,
            "value": value, "sem": sem, "n": n, "verdict": verdict_text, "source": source}


def scaling_claims(fig3_rows: list[dict]) -> list[dict]:
    """v_inf ~ h^{3/2} and T ~ h^{3/2} from the Figure 3 ensemble (one angle: the most common)."""
    angles = defaultdict(list)
    for r in fig3_rows:
        angles[_num(r, "theta")].append(r)
    if not angles:
        return []
    theta, rows = max(angles.items(), key=lambda kv: len(kv[1]))
    rows = sorted(rows, key=lambda r: _num(r, "h_d"))
    h = [_num(r, "h_d") for r in rows]
    out = []
    for key, claim, eq in (("v_inf", "v_inf ∝ h^{3/2}", "Eq. 8 (Fig. 3)"),
                           ("T_fit", "T ∝ h^{3/2}", "Eq. 8 (Fig. 3)")):
        fit = power_law_exponent(h, [_num(r, f"{key}_mean") for r in rows], [_num(r, f"{key}_sem") for r in rows])
        seeds = min((int(_num(r, "n_seeds")) for r in rows), default=0)
        hs = ", ".join(f"{x:g}" for x in h)
        out.append(_row(claim, "exponent 3/2", eq,
                        f"exponent of seed-mean {key} over h = {hs} d at {theta:g}° (χ²/dof {fit['chi2_dof']:.3g})",
                        fit["b"], fit["b_se"], f"{len(rows)} thicknesses × ≥{seeds} seeds",
                        verdict(fit["b"], fit["b_se"], PAPER_EXPONENT), "fig3_ensemble.csv"))
    return out


def _groups(fig5_rows: list[dict], attrs_of: dict) -> list[dict]:
    """Per (scene, group): seed means +- sem of the Figure 5 quantities, with d, g, h, theta, H_COM."""
    by = defaultdict(list)
    for r in fig5_rows:
        by[(r["scene"], r["group"])].append(r)
    out = []
    for (scene, group), rows in by.items():
        a = attrs_of.get((scene, rows[0]["case"]), {})
        g = {"scene": scene, "group": group, "n": len(rows), "theta": _num(rows[0], "theta"),
             "H_com": _num(rows[0], "H_com"), "h_d": _num(rows[0], "h_d"),
             "d": float(a.get("d", 0.1)), "g": float(a.get("g", 9.81))}
        for key in ("dem_eps", "dem_L_flat", "ratio_dem_eq19_measured_eps", "ratio_vpeak_eq25_one_mode"):
            s = mean_sem([_num(r, key) for r in rows])
            g[key], g[key + "_sem"] = s["mean"], s["sem"]
        out.append(g)
    return out


def runout_claims(fig5_rows: list[dict], attrs_of: dict, rh: theory.Rheology) -> list[dict]:
    """The flat-plane and runout claims (Eqs. 14, 19, 20, 25) from the Figure 5 cases."""
    groups = [g for g in _groups(fig5_rows, attrs_of) if math.isfinite(g["dem_eps"])]
    if not groups:
        return []
    out = []
    for g in groups:
        g["h_thr_ratio"] = g["h_d"] * g["d"] / float(theory.threshold_thickness(g["H_com"], g["d"], g["theta"], rh))

    # Eq. 14: for h > h_thr the exit energy does not depend on h (same theta, H_COM, d, g)
    pairs = defaultdict(list)
    for g in groups:
        pairs[(g["theta"], g["H_com"], g["d"], g["g"])].append(g)
    for (theta, H, d, grav), gs in sorted(pairs.items()):
        if len({x["h_d"] for x in gs}) < 2:
            continue
        thin, thick = min(gs, key=lambda x: x["h_d"]), max(gs, key=lambda x: x["h_d"])
        r, rs = _ratio_sem(thick["dem_eps"], thick["dem_eps_sem"], thin["dem_eps"], thin["dem_eps_sem"])
        out.append(_row("ε_s independent of h for h > h_thr", "ratio 1 when both h > h_thr", "Eq. 14",
                        f"ε(h = {thick['h_d']:g} d) / ε(h = {thin['h_d']:g} d) at θ = {theta:g}°, H_COM = {H:g} m "
                        f"(h/h_thr = {thin['h_thr_ratio']:.2g} and {thick['h_thr_ratio']:.2g})",
                        r, rs, f"{thin['n']} + {thick['n']} seeds", verdict(r, rs, 1.0), "fig5_runout.csv"))

    # Eq. 19: the high-energy half of the points
    eps_cut = float(np.median([g["dem_eps"] for g in groups]))
    high = [g for g in groups if g["dem_eps"] >= eps_cut]
    for g in sorted(high, key=lambda x: -x["dem_eps"]):
        v, s = g["ratio_dem_eq19_measured_eps"], g["ratio_dem_eq19_measured_eps_sem"]
        out.append(_row("L̄_COM below Eq. 19 at high energy", "L̄_COM ≤ ε_s/(μ0 g)", "Eq. 19 (Fig. 5)",
                        f"L̄_COM / Eq. 19 at ε = {g['dem_eps']:.3g} J/kg ({g['scene']} {g['group']})",
                        v, s, f"{g['n']} seeds", verdict(v, s, 1.0, "at_most"), "fig5_runout.csv"))

    # Eq. 20: thick points, L_COM against H_COM / mu0
    for g in sorted((g for g in groups if g["h_thr_ratio"] >= THICK), key=lambda x: -x["h_thr_ratio"]):
        L = g["H_com"] / math.tan(math.radians(g["theta"])) + g["dem_L_flat"]
        limit = g["H_com"] / rh.mu0
        v, s = L / limit, g["dem_L_flat_sem"] / limit
        out.append(_row("L_COM → H_COM/μ0 for h ≫ h_thr", "L_COM μ0 / H_COM → 1", "Eq. 20",
                        f"L_COM / (H_COM/μ0) at h/h_thr = {g['h_thr_ratio']:.3g} ({g['scene']} {g['group']}; "
                        f"μ0 = {rh.mu0:.3g} calibrated)", v, s, f"{g['n']} seeds", verdict(v, s, 1.0),
                        "fig5_runout.csv"))

    # Eq. 25: the peak velocity bound, every point; the largest ratio is the one that can break it
    worst = max(groups, key=lambda x: x["ratio_vpeak_eq25_one_mode"])
    v, s = worst["ratio_vpeak_eq25_one_mode"], worst["ratio_vpeak_eq25_one_mode_sem"]
    n_above = sum(1 for g in groups if verdict(g["ratio_vpeak_eq25_one_mode"],
                                               g["ratio_vpeak_eq25_one_mode_sem"], 1.0, "at_most") == "differs")
    out.append(_row("v_max ≤ Eq. 25", "v_COM,max ≤ 1.25 √(g H_COM (1 − μ0/tanθ))", "Eq. 25",
                    f"largest v_peak / Eq. 25 of {len(groups)} points ({worst['scene']} {worst['group']}); "
                    f"{n_above} resolved above 1", v, s, f"{worst['n']} seeds", verdict(v, s, 1.0, "at_most"),
                    "fig5_runout.csv"))
    return out


def creeping_layer(cases, rh, times_rel=(0.25, 0.5, 0.75, 1.0, 1.25, 1.5)) -> dict:
    """DEM velocity where Eq. 16 has locked the layer, over the DEM surface velocity, per seed.

    ``cases``: (com, profiles, attrs) of the deceleration seeds.  For each seed the latest time in
    ``times_rel`` [s after the switch] at which Eq. 16's locked zone covers >= CREEP_MIN_LOCKED of
    h_flow while the DEM surface still moves is used: the ratio is the mean DEM vx over the DEM bins
    inside the locked zone divided by the largest DEM vx of that profile.
    """
    ratios, used = [], []
    for com, prof, attrs in cases:
        fp = compare.flat_profiles(com, prof, attrs, rh, times_rel, solver=False)
        y_th, y_dem = fp["y_th"], fp["y_dem"]
        best = None
        for k, t in enumerate(fp["t_rel"]):
            locked = y_th[fp["v_eq16"][k] <= 0.0]
            v = fp["v_dem"][k]
            top = np.nanmax(v) if np.any(np.isfinite(v)) else float("nan")
            if locked.size == 0 or not (top > 0):
                continue
            y_lock = float(locked.min())  # Eq. 16 locks from the base up: depths below y_lock are at rest
            if (fp["h_flow"] - y_lock) / fp["h_flow"] < CREEP_MIN_LOCKED:
                continue
            inside = (y_dem >= y_lock) & (y_dem <= fp["h_flow"]) & np.isfinite(v)
            if inside.sum() < 2:
                continue
            best = (float(np.mean(v[inside]) / top), float(t))
        if best is not None:
            ratios.append(best[0])
            used.append(best[1])
    s = mean_sem(ratios)
    return {"ratio": s["mean"], "sem": s["sem"], "n": s["n"], "t_rel": used}


def creep_claim(cases, rh) -> list[dict]:
    if not cases:
        return []
    c = creeping_layer(cases, rh)
    if c["n"] == 0:
        return [_row("creeping layer on the flat plane", "flow continues below the stop depth", "Fig. 4",
                     "no profile with a locked zone of Eq. 16", float("nan"), float("nan"), "0 seeds",
                     "not resolved", "profiles.h5")]
    times = ", ".join(f"{t:.2g}" for t in c["t_rel"])
    if math.isfinite(c["sem"]):
        moving = "creeping (resolved > 0)" if c["ratio"] - VERDICT_Z * c["sem"] > 0 else "not resolved above 0"
    else:
        moving = "not resolved"
    return [_row("creeping layer on the flat plane", "flow continues below the stop depth", "Fig. 4",
                 f"mean DEM v in Eq. 16's locked zone / DEM surface v, at t − t_s = {times} s",
                 c["ratio"], c["sem"], f"{c['n']} seeds", moving, "profiles.h5")]


NOTES = [
    "The paper's claims against the DEM ensemble of this run.  value ± sem: over seeds (power-law exponents: "
    "weighted fit of the seed means, SE widened by √(χ²/dof) when above 1).",
    f"verdict: 'consistent' = the claim lies within {VERDICT_Z:g} sem of the value (for a bound: the value is "
    f"not resolved above it); 'differs' = it does not; 'not resolved' = one seed or too few points.  "
    f"h ≫ h_thr: h/h_thr ≥ {THICK:g} with h_thr from Eq. 15 and the calibrated paper law.",
]


def claims_table(fig3_csv, fig5_csv, runout_attrs: dict, decel_cases, rh) -> list[dict]:
    """All rows: ``runout_attrs`` {(scene, case): attrs}, ``decel_cases`` [(com, profiles, attrs)]."""
    rows = scaling_claims(_read_csv(fig3_csv))
    rows += runout_claims(_read_csv(fig5_csv), runout_attrs, rh)
    rows += creep_claim(decel_cases, rh)
    return rows


def make_claims(fig3_csv, fig5_csv, runout_com, decel_com, decel_profiles, rheology_path, csv_path, md_path):
    """File-level entry point (workflow rule ``paper_claims``)."""
    from analysis.post.h5io import read
    from analysis.science.models import PAPER, load_models
    from analysis.science.tables import write_table

    rh = load_models(rheology_path)[PAPER].rheology()
    attrs = {}
    for p in runout_com:
        _, a = read(p)
        attrs[(str(a.get("scene")), str(a.get("case")))] = a
    cases = []
    for c, p in zip(decel_com, decel_profiles):
        com, _ = read(c)
        prof, a = read(p)
        cases.append((com, prof, a))
    rows = claims_table(fig3_csv, fig5_csv, attrs, cases, rh)
    write_table(rows, csv_path, md_path, notes=NOTES)
    return rows
