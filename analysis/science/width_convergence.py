"""Width convergence of the steady incline flows (issue 18 item 5; ``config/width.yaml``, docs/calibration.md
"Width convergence"): the periodic width from which the steady state of a layer no longer changes.

The calibration's steady flows run 48 d wide, Figures 3-5 96 d wide; the scenes ``width_*`` run the same
layer (one thickness h, one angle theta) at several widths W (in grain diameters d), several seeds each
(independent packings).

Per case (one scene, h, theta, W, seed), SI units:

- ``v_inf`` [m/s]: the steady v_COM exactly as the calibration measures it (``calibration.measure_case``,
  ``SteadyCase.v_com_final``: the mean of v_COM over the steady window t >= t_start, t_start the DEM's own
  window start, com.h5 ``steady_window_start``); ``v_inf_time_sem`` its block standard error (5 blocks);
- ``u_b`` [m/s]: the plateau's apparent basal slip velocity as Figure 3 measures it (``figure3.plateau_slip``:
  ``measure_slip`` on the window-averaged profiles, on h_flow = h nu_settled / nu, nu the paper model's of a
  rheology file, by default the tracked calibration ``docs/paper/rheology.json``);
- ``nu_bulk`` [1]: the bulk solid (area) fraction of the window-averaged profiles (``SteadyCase.nu_mean``: the
  mean over the bulk bins, 3 d below the flowing surface to 3 d above the base);
- ``t_stop`` [s]: the simulated time at which the run stopped (com.h5 ``stop_time``, the steady stop; the
  last sample if the file has none).

Per group (scene, h, theta, W; seeds pooled, ``ensemble.mean_sem``): mean, sem = std(ddof=1)/sqrt(n) (NaN for
one seed: not resolved), n (the seeds with a finite value), ``*_half95`` = t_{0.975, n-1} sem, the half-width
of the 95 % Student-t interval (``ensemble.t_halfwidth``).

Differences (independent packings, so nothing is paired): for every W, diff = mean(W) - mean(W_ref) with
W_ref the widest width of the same scene, its 95 % Welch half-width (``ensemble.welch_interval``, Welch-
Satterthwaite degrees of freedom ``*_diff_dof``), and the relative difference diff / mean(W_ref) (``*_pct``, in
%; the half-width relative to the same mean is the *resolution*).  Verdict per width: "resolved" when the
95 % interval excludes 0, else "not resolved (resolution X %)" (never 0), or "not resolved (fewer than 2
seeds)" when either ensemble has no sem.

Converged width (``converged_width``, on v_inf): the narrowest width W such that every width from W up to
(not including) the widest is not resolved from the widest at a resolution below ``RESOLUTION_AIM`` (2 %);
None when no width qualifies ("the ensemble does not resolve convergence at the 2 % level").

The systematic between the calibration's width (48 d) and the figures' width (96 d): the same difference,
48 d against 96 d, with its Welch interval, set against the calibration's quoted error of the same flow
(``docs/paper/tables/calibration_ensemble.csv``, group of the same h and theta: v_com_final's sem over seeds
when it is resolved, else v_com_final_sigma, the error the calibration's fits use): "below the quoted error"
when the whole 95 % interval of the systematic lies within +- the quoted error, "above the quoted error" when
it lies wholly outside, else "not resolved against the quoted error".

    python -m analysis.science.width_convergence RESULTS_DIR OUT_DIR [--scenes width_h24 width_h48]

reads RESULTS_DIR/<scene>/*/com.h5 and the profiles.h5 beside each (a failed case has no com.h5: the tables
give n per width) and writes OUT_DIR/width_convergence.{csv,md,png,json}.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from analysis.post.atomic import atomic_path
from analysis.post.h5io import read
from analysis.science import ensemble
from analysis.science.tables import plus_minus, strict_json, write_table

TRACKED = Path(__file__).resolve().parents[2] / "docs" / "paper"
RHEOLOGY = TRACKED / "rheology.json"  # the calibration's nu (h_flow of u_b)
CALIBRATION_TABLE = TRACKED / "tables" / "calibration_ensemble.csv"  # the calibration's quoted errors
SCENE_PREFIX = "width_"
RESOLUTION_AIM = 0.02  # a width is converged when not resolved from the widest at a resolution below 2 %
CALIBRATION_WIDTH_D = 48.0  # config/paper.yaml, scene steady
FIGURES_WIDTH_D = 96.0  # config/paper.yaml, Figures 3-5
QUANTITIES = ("v_inf", "u_b", "nu_bulk", "t_stop")
COMPARED = ("v_inf", "u_b", "nu_bulk")  # differences from the widest
OUT_NAMES = {"csv": "width_convergence.csv", "md": "width_convergence.md", "png": "width_convergence.png",
             "json": "width_convergence.json"}
REFERENCE = "reference (widest)"
SCHEMA = "longrunout.width_convergence/1"


# ----------------------------------------------------------------------------- one case
def _num(v):
    if v is None or (isinstance(v, str) and v.strip().lower() in ("", "none", "nan")):
        return None
    return float(v)


def _key(attrs) -> tuple[str, str]:
    return str(attrs.get("scene")), str(attrs.get("case"))


def measure_cases(com_paths, profile_paths, rheology=RHEOLOGY) -> list[dict]:
    """One row per com.h5: scene, case, h_d, theta, width_d, seed, v_inf, v_inf_time_sem, u_b, u_b_err, nu_bulk,
    t_start, t_stop and a note (module docstring).  A case without a profiles.h5, or whose profiles cannot be
    measured, keeps its t_stop and gets NaN for the rest (the note says why)."""
    from analysis.science.calibration import measure_case
    from analysis.science.figure3 import plateau_slip
    from analysis.science.models import load_model

    nan = float("nan")
    prof_by = {}
    for p in profile_paths or ():
        prof, a = read(p)
        prof_by[_key(a)] = (prof, a, p)
    coms = [(Path(p), *read(p)) for p in com_paths]
    with_prof = [(p, prof_by[_key(ca)][2]) for p, _, ca in coms if _key(ca) in prof_by]
    ub = plateau_slip([p for p, _ in with_prof], [q for _, q in with_prof], load_model(rheology)) if with_prof else {}
    rows = []
    for p, com, ca in coms:
        key = _key(ca)
        stop = _num(ca.get("stop_time"))
        row = {"scene": key[0], "case": key[1], "group": ensemble.group_name(key[1]), "h_d": _num(ca.get("h_d")),
               "theta": _num(ca.get("theta")), "width_d": _num(ca.get("width_d")), "H_com": _num(ca.get("H_com")),
               "d": _num(ca.get("d")), "g": _num(ca.get("g")), "seed": ensemble.seed_of(ca),
               "fidelity": str(ca.get("fidelity", "")), "v_inf": nan, "v_inf_time_sem": nan, "u_b": nan,
               "u_b_err": nan, "nu_bulk": nan, "t_start": nan,
               "t_stop": stop if stop is not None else float(np.asarray(com["time"], float)[-1]), "note": "",
               "attrs": ca}
        if key not in prof_by:
            row["note"] = "no profiles.h5: v_inf, u_b, nu_bulk not measured"
        else:
            prof, pa, _ = prof_by[key]
            try:
                c = measure_case(com, prof, pa, com_attrs=ca)
            except (ValueError, KeyError, TypeError) as exc:
                row["note"] = f"profiles not measured ({exc})"
            else:
                row.update(v_inf=c.v_com_final, v_inf_time_sem=c.v_com_time_sem, nu_bulk=c.nu_mean, t_start=c.t_start)
                row["u_b"], row["u_b_err"] = ub.get(key, (nan, nan))
        rows.append(row)
    return sorted(rows, key=lambda r: (r["scene"], r["h_d"] or 0, r["theta"] or 0, r["width_d"] or 0, r["seed"] or 0))


# ----------------------------------------------------------------------------- ensembles and differences
def group_rows(cases: list[dict]) -> list[dict]:
    """One row per (scene, h, theta, width): mean, sem, n, half95 of every quantity (module docstring), the seeds
    found and the seeds of the scene missing at this width; sorted by scene, then width."""
    by_scene: dict[str, set] = {}
    for c in cases:
        by_scene.setdefault(c["scene"], set()).add(c["seed"])
    out = []
    for g in ensemble.group(cases, attrs_of=lambda r: r):
        c0 = g[0]
        seeds = [c["seed"] for c in g]
        row = {"scene": c0["scene"], "group": c0["group"], "h_d": c0["h_d"], "theta": c0["theta"],
               "width_d": c0["width_d"], "n_cases": len(g), "seeds": " ".join(str(s) for s in seeds),
               "missing_seeds": " ".join(str(s) for s in sorted(by_scene[c0["scene"]] - set(seeds),
                                                                key=lambda s: (s is None, s or 0)))}
        for q in QUANTITIES:
            s = ensemble.mean_sem([c[q] for c in g])
            row[f"{q}_mean"], row[f"{q}_sem"], row[f"{q}_n"], row[f"{q}_half95"] = s["mean"], s["sem"], s["n"], s["ci"]
        row["v_inf_time_sem_mean"] = ensemble.mean_sem([c["v_inf_time_sem"] for c in g])["mean"]
        row["notes"] = "; ".join(dict.fromkeys(f"s{c['seed']}: {c['note']}" for c in g if c["note"]))
        out.append(row)
    out.sort(key=lambda r: (r["scene"], r["h_d"] or 0, r["theta"] or 0, r["width_d"] or 0))
    return out


def verdict(resolved: bool, rel_half: float) -> str:
    """'resolved', 'not resolved (resolution X %)' or 'not resolved (fewer than 2 seeds)'."""
    if resolved:
        return "resolved"
    if not math.isfinite(rel_half):
        return "not resolved (fewer than 2 seeds)"
    return f"not resolved (resolution {100 * rel_half:.2g} %)"


def difference(a: dict, b: dict, q: str) -> dict:
    """mean_a - mean_b of quantity ``q`` of two group rows: ``diff``, Welch ``half95`` and ``dof``, relative
    ``pct`` and ``half95_pct`` (of mean_b, in %), ``resolved`` (the 95 % interval excludes 0) and ``verdict``."""
    ma, mb = a[f"{q}_mean"], b[f"{q}_mean"]
    diff = ma - mb
    half = ensemble.welch_interval(a[f"{q}_sem"], a[f"{q}_n"], b[f"{q}_sem"], b[f"{q}_n"])
    dof = ensemble.welch_dof(a[f"{q}_sem"], a[f"{q}_n"], b[f"{q}_sem"], b[f"{q}_n"])
    ref = abs(mb) if math.isfinite(mb) and mb != 0 else float("nan")
    rel, rel_half = diff / ref, half / ref
    resolved = bool(math.isfinite(half) and math.isfinite(diff) and abs(diff) > half)
    return {"diff": diff, "half95": half, "dof": dof, "pct": 100 * rel, "half95_pct": 100 * rel_half,
            "resolved": resolved, "verdict": verdict(resolved, rel_half)}


NO_DIFFERENCE = {"diff": float("nan"), "half95": float("nan"), "dof": float("nan"), "pct": float("nan"),
                 "half95_pct": float("nan"), "resolved": False}


def _put(row: dict, q: str, d: dict) -> None:
    for k in ("diff", "half95", "dof", "pct", "half95_pct"):
        row[f"{q}_diff_{k}" if k != "diff" else f"{q}_diff"] = d[k]
    row[f"{q}_resolved"], row[f"{q}_verdict"] = d["resolved"], d["verdict"]


def converged_width(rows: list[dict], aim=RESOLUTION_AIM) -> tuple[float | None, str]:
    """(the converged width [d] or None, a sentence) of one scene's rows (vs-widest differences of v_inf,
    module docstring)."""
    rows = sorted(rows, key=lambda r: r["width_d"])
    widest = rows[-1]["width_d"] if rows else float("nan")
    narrower = rows[:-1]

    def ok(r):
        return (not r["v_inf_resolved"]) and math.isfinite(r["v_inf_diff_half95_pct"]) \
            and r["v_inf_diff_half95_pct"] < 100 * aim

    best = None
    for i in range(len(narrower) - 1, -1, -1):  # from the widest down, as long as every width qualifies
        if not ok(narrower[i]):
            break
        best = narrower[i]["width_d"]
    each = "; ".join(f"{r['width_d']:g} d: {r['v_inf_verdict']}" for r in narrower) or "one width only"
    if best is None:
        return None, (f"the ensemble does not resolve convergence at the {100 * aim:g} % level "
                      f"(v_inf against the widest, {widest:g} d: {each})")
    upto = narrower[-1]["width_d"]
    span = f"the width {best:g} d is" if best == upto else f"every width from {best:g} d to {upto:g} d is"
    return best, (f"converged from {best:g} d: {span} not resolved from the widest "
                  f"({widest:g} d), at a resolution below {100 * aim:g} % ({each})")


# ----------------------------------------------------------------------------- the calibration's quoted error
def calibration_errors(path=CALIBRATION_TABLE) -> dict:
    """{(h_d, theta): row} of the calibration's ensemble table (empty when the file is missing)."""
    path = Path(path) if path is not None else None
    if path is None or not path.exists():
        return {}
    with path.open(newline="") as fh:
        return {(round(float(r["h_d"]), 6), round(float(r["theta"]), 6)): r for r in csv.DictReader(fh)}


def quoted_error(cal: dict, h_d, theta) -> dict:
    """The calibration's quoted error of v_COM of the flow (h_d, theta), relative, in %: its sem over seeds when
    resolved, else v_com_final_sigma (the fit's error); NaN and kind 'none' when the table has no such flow."""
    nan = float("nan")
    r = cal.get((round(float(h_d), 6), round(float(theta), 6))) if h_d is not None and theta is not None else None
    if r is None:
        return {"calibration_group": "", "calibration_v_inf": nan, "calibration_n_seeds": 0,
                "calibration_sem_pct": nan, "calibration_sigma_pct": nan, "quoted_error_pct": nan,
                "quoted_error_kind": "none (no calibration flow at this h and theta)"}
    v = float(r["v_com_final_mean"])
    sem = float(r.get("v_com_final_sem") or "nan")
    sig = float(r.get("v_com_final_sigma") or "nan")
    use_sem = math.isfinite(sem)
    return {"calibration_group": r.get("group", ""), "calibration_v_inf": v,
            "calibration_n_seeds": int(float(r.get("n_seeds") or 0)),
            "calibration_sem_pct": 100 * sem / v, "calibration_sigma_pct": 100 * sig / v,
            "quoted_error_pct": 100 * (sem if use_sem else sig) / v,
            "quoted_error_kind": "sem over seeds" if use_sem else
            "σ of the fit: the sem over seeds is not resolved (one seed), the time standard error is quoted"}


def against_quoted(pct, half_pct, quoted_pct) -> str:
    """The systematic (pct +- half_pct) against the quoted error (module docstring)."""
    if not math.isfinite(quoted_pct):
        return "no quoted error to compare with"
    if not (math.isfinite(pct) and math.isfinite(half_pct)):
        return "not resolved (fewer than 2 seeds)"
    if abs(pct) + half_pct < quoted_pct:
        return "below the quoted error"
    if abs(pct) - half_pct > quoted_pct:
        return "above the quoted error"
    return "not resolved against the quoted error"


# ----------------------------------------------------------------------------- the whole analysis
def analyse(cases: list[dict], calibration=CALIBRATION_TABLE) -> dict:
    """{"cases", "groups" (one row per width, differences from the widest), "systematic" (48 d against 96 d,
    one row per scene), "scenes" (the headline numbers per scene)} from ``measure_cases`` rows."""
    groups = group_rows(cases)
    cal = calibration_errors(calibration)
    scenes, systematic = {}, []
    for scene in dict.fromkeys(r["scene"] for r in groups):
        rs = [r for r in groups if r["scene"] == scene]
        ref = max(rs, key=lambda r: r["width_d"])
        for r in rs:
            r["ref_width_d"] = ref["width_d"]
            r["comparison"] = "vs widest"
            for q in COMPARED:
                _put(r, q, difference(r, ref, q) if r is not ref else {**NO_DIFFERENCE, "verdict": REFERENCE})
        conv, text = converged_width(rs)
        for r in rs:
            r["converged_width_d"] = conv if conv is not None else float("nan")
        by_w = {r["width_d"]: r for r in rs}
        a, b = by_w.get(CALIBRATION_WIDTH_D), by_w.get(FIGURES_WIDTH_D)
        q_err = quoted_error(cal, ref["h_d"], ref["theta"])
        srow = {k: ref[k] for k in ("scene", "h_d", "theta")}
        srow.update(group=f"{a['group'] if a else '-'} vs {b['group'] if b else '-'}", width_d=CALIBRATION_WIDTH_D,
                    ref_width_d=FIGURES_WIDTH_D, comparison="calibration (48 d) vs figures (96 d)")
        if a is not None and b is not None:
            for k in ("n_cases", "seeds", "missing_seeds", *(f"{q}_{s}" for q in QUANTITIES
                                                           for s in ("mean", "sem", "n", "half95"))):
                srow[k] = a[k]
                srow[f"ref_{k}"] = b[k]
            for q in COMPARED:
                _put(srow, q, difference(a, b, q))
        else:
            srow["notes"] = f"no {CALIBRATION_WIDTH_D:g} d or no {FIGURES_WIDTH_D:g} d case"
            for q in COMPARED:
                _put(srow, q, {**NO_DIFFERENCE, "verdict": "not measured"})
        srow.update(q_err)
        srow["vs_quoted_error"] = against_quoted(srow["v_inf_diff_pct"], srow["v_inf_diff_half95_pct"],
                                                 q_err["quoted_error_pct"])
        systematic.append(srow)
        scenes[scene] = {
            "h_d": ref["h_d"], "theta": ref["theta"], "widths_d": [r["width_d"] for r in rs], "widest_d": ref["width_d"],
            "n_seeds": {f"{r['width_d']:g}": r["v_inf_n"] for r in rs},
            "v_inf_widest": ref["v_inf_mean"], "v_inf_widest_half95": ref["v_inf_half95"],
            "systematic_48_vs_96": srow["v_inf_diff"], "systematic_48_vs_96_half95": srow["v_inf_diff_half95"],
            "systematic_48_vs_96_pct": srow["v_inf_diff_pct"],
            "systematic_48_vs_96_half95_pct": srow["v_inf_diff_half95_pct"],
            "systematic_48_vs_96_dof": srow["v_inf_diff_dof"],
            "systematic_48_vs_96_verdict": srow["v_inf_verdict"],
            "calibration_group": q_err["calibration_group"],
            "calibration_quoted_error_pct": q_err["quoted_error_pct"],
            "calibration_quoted_error_kind": q_err["quoted_error_kind"],
            "systematic_vs_quoted_error": srow["vs_quoted_error"],
            "converged_width_d": conv, "convergence": text,
        }
    return {"cases": cases, "groups": groups, "systematic": systematic, "scenes": scenes}


# ----------------------------------------------------------------------------- outputs
def _pct(value, half) -> str:
    if not math.isfinite(value):
        return "nan"
    return f"{value:+.2f} ± {half:.2f} %" if math.isfinite(half) else f"{value:+.2f} % (not resolved)"


def _pm(value, half, fmt) -> str:
    return plus_minus(value, half, fmt=fmt, half_fmt="{:.2g}")


MD_COLUMNS = ("scene", "W [d]", "n", "v∞ [m/s]", "Δv∞ vs widest", "verdict", "u_b [m/s]", "ν bulk", "t_stop [s]")


def md_rows(groups: list[dict]) -> list[dict]:
    """The reader's columns: values as 'mean ± 95 % half-width', the difference from the widest in %."""
    return [{"scene": r["scene"], "W [d]": f"{r['width_d']:g}", "n": r["v_inf_n"],
             "v∞ [m/s]": _pm(r["v_inf_mean"], r["v_inf_half95"], "{:.3f}"),
             "Δv∞ vs widest": "—" if r["v_inf_verdict"] == REFERENCE else _pct(r["v_inf_diff_pct"],
                                                                              r["v_inf_diff_half95_pct"]),
             "verdict": r["v_inf_verdict"], "u_b [m/s]": _pm(r["u_b_mean"], r["u_b_half95"], "{:.3f}"),
             "ν bulk": _pm(r["nu_bulk_mean"], r["nu_bulk_half95"], "{:.4f}"),
             "t_stop [s]": _pm(r["t_stop_mean"], r["t_stop_half95"], "{:.1f}")} for r in groups]


def t_quantile_note(groups: list[dict]) -> str:
    ns = sorted({int(r[f"{q}_n"]) for r in groups for q in QUANTITIES if int(r[f"{q}_n"]) >= 2})
    used = ", ".join(f"n = {n}: t = {ensemble.t_quantile(n - 1):.3g}" for n in ns) or "none (no width has 2 seeds)"
    return (f"t quantiles used for the n seeds of a width (95 %, two-sided, n − 1 degrees of freedom): {used}; "
            "a difference uses t at its Welch–Satterthwaite degrees of freedom (`*_diff_dof` in the CSV).")


def notes(res: dict) -> list[str]:
    out = [
        "Width convergence of the steady incline flows (`analysis.science.width_convergence`, config/width.yaml): "
        "one row per scene and periodic width W, seeds pooled (n: seeds with a measured v∞).",
        "v∞: the calibration's steady v_COM (mean over the DEM's steady window); u_b: Figure 3's plateau slip "
        "velocity (apparent slip of the window-averaged profile); ν bulk: bulk solid fraction; t_stop: simulated "
        "time of the steady stop.  Values: mean ± 95 % Student-t half-width over seeds.",
        "Δv∞ vs widest: (v∞(W) − v∞(widest)) / v∞(widest), ± the 95 % Welch half-width (independent packings); "
        "verdict: resolved when that interval excludes 0, else not resolved at the resolution shown "
        "(the half-width in %).",
        ensemble.T_INTERVAL_NOTE,
        t_quantile_note(res["groups"]),
    ]
    for scene, s in res["scenes"].items():
        sys_row = next(r for r in res["systematic"] if r["scene"] == scene)
        out.append(f"{scene} (h = {s['h_d']:g} d, θ = {s['theta']:g}°): {s['convergence']}.")
        out.append(f"{scene}, 48 d (the calibration's width) against 96 d (the figures'): Δv∞ = "
                   f"{_pct(s['systematic_48_vs_96_pct'], s['systematic_48_vs_96_half95_pct'])} "
                   f"({s['systematic_48_vs_96_verdict']}); the calibration's quoted error of this flow "
                   f"({s['calibration_group'] or 'none'}): "
                   + (f"{s['calibration_quoted_error_pct']:.2g} % ({s['calibration_quoted_error_kind']})"
                      if math.isfinite(s["calibration_quoted_error_pct"]) else "none")
                   + f": {sys_row['vs_quoted_error']}.")
    missing = [f"{c['scene']}/{c['case']}: {c['note']}" for c in res["cases"] if c["note"]]
    if missing:
        out.append("Not measured: " + "; ".join(missing) + ".")
    return out


def summary(res: dict) -> dict:
    """The headline numbers (width_convergence.json): per scene the 48-vs-96 systematic of v_inf in % with its
    95 % half-width, the converged width (null if none) and the settings."""
    return strict_json({"schema": SCHEMA, "quantity": "v_inf", "level": ensemble.LEVEL,
                       "resolution_aim_pct": 100 * RESOLUTION_AIM, "calibration_width_d": CALIBRATION_WIDTH_D,
                       "figures_width_d": FIGURES_WIDTH_D, **res["scenes"]})


def figure(res: dict, path) -> None:
    """v_inf against W (log axis), one panel per scene: seed means with their 95 % interval, each seed, the
    widest's mean ± 2 %, the calibration's and the figures' widths marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from analysis.science.figure_style import _footer, provenance

    scenes = list(res["scenes"]) or ["none"]
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 4.4), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        rs = [r for r in res["groups"] if r["scene"] == scene]
        if not rs:
            ax.text(0.5, 0.5, "no cases", ha="center", transform=ax.transAxes)
            continue
        s = res["scenes"][scene]
        w = np.array([r["width_d"] for r in rs], float)
        m = np.array([r["v_inf_mean"] for r in rs], float)
        e = np.nan_to_num(np.array([r["v_inf_half95"] for r in rs], float))
        ref = s["v_inf_widest"]
        if math.isfinite(ref):
            ax.axhspan(ref * (1 - RESOLUTION_AIM), ref * (1 + RESOLUTION_AIM), color="0.85", lw=0,
                       label=f"widest ± {100 * RESOLUTION_AIM:g} %")
        for x, lab in ((CALIBRATION_WIDTH_D, "calibration"), (FIGURES_WIDTH_D, "figures")):
            ax.axvline(x, color="0.5", lw=0.8, ls=":")
            ax.text(x, 1.0, f" {lab}", rotation=90, va="top", ha="right", fontsize=7, color="0.4",
                    transform=ax.get_xaxis_transform())
        cs = [c for c in res["cases"] if c["scene"] == scene and math.isfinite(c["v_inf"])]
        ax.plot([c["width_d"] for c in cs], [c["v_inf"] for c in cs], "o", ms=3, color="0.55", mfc="none",
                label="each seed")
        ax.errorbar(w, m, yerr=e, fmt="s-", color="C0", ms=5, capsize=3, lw=1.2,
                    label="mean ± 95 % (Student-t)")
        conv = s["converged_width_d"]
        if conv is not None:
            ax.axvline(conv, color="C2", lw=1.0, label=f"converged from {conv:g} d")
        ax.set_xscale("log")
        ax.set_xticks(w)
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("periodic width W [d]")
        ax.set_ylabel(r"steady $v_\infty$ [m/s]")
        ax.set_title(f"{scene}: h = {s['h_d']:g} d, θ = {s['theta']:g}°\n48 vs 96 d: "
                     f"{_pct(s['systematic_48_vs_96_pct'], s['systematic_48_vs_96_half95_pct'])}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6.5, loc="lower right")
    fig.subplots_adjust(bottom=0.24, wspace=0.35)
    _footer(fig, provenance([c["attrs"] for c in res["cases"]]) if res["cases"] else "no cases")
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=150)
    plt.close(fig)


CSV_FIRST = ("scene", "group", "comparison", "h_d", "theta", "width_d", "ref_width_d", "n_cases", "seeds",
             "missing_seeds")


def write_outputs(res: dict, csv_path, md_path, png_path, json_path) -> None:
    rows = res["groups"] + res["systematic"]
    cols = list(CSV_FIRST) + [k for r in rows for k in r if k not in CSV_FIRST]
    cols = list(dict.fromkeys(cols))
    write_table(rows, csv_path, md_path, notes=notes(res), columns=cols, md_rows=md_rows(res["groups"]))
    figure(res, png_path)
    with atomic_path(json_path) as tmp:
        Path(tmp).write_text(json.dumps(summary(res), indent=1, allow_nan=False) + "\n")


def make_width_convergence(com_paths, profile_paths, csv_path, md_path, png_path, json_path, rheology=RHEOLOGY,
                           calibration=CALIBRATION_TABLE) -> dict:
    """Measure every case, pool the seeds, compare the widths and write the four outputs; returns ``analyse``'s.
    ValueError without any com.h5 (a config without width_* scenes)."""
    if not list(com_paths):
        raise ValueError("no com.h5 to compare: the config has no width_* scenes (config/width.yaml has two)")
    res = analyse(measure_cases(com_paths, profile_paths, rheology), calibration)
    write_outputs(res, csv_path, md_path, png_path, json_path)
    return res


def find_cases(results_dir, scenes=None) -> tuple[list[Path], list[Path]]:
    """(com.h5 paths, profiles.h5 paths) under RESULTS_DIR/<scene>/*/ for ``scenes`` (default: every folder
    named width_*)."""
    root = Path(results_dir)
    if scenes is None:
        scenes = sorted(p.name for p in root.glob(f"{SCENE_PREFIX}*") if p.is_dir())
    com = sorted(p for s in scenes for p in (root / s).glob("*/com.h5"))
    prof = [p.with_name("profiles.h5") for p in com if p.with_name("profiles.h5").exists()]
    return com, prof


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results_dir", help="the workflow's results/ (reads <scene>/*/com.h5 and profiles.h5)")
    ap.add_argument("out_dir", help="where width_convergence.{csv,md,png,json} go")
    ap.add_argument("--scenes", nargs="+", default=None, help="scenes to read (default: every width_* folder)")
    ap.add_argument("--rheology", default=str(RHEOLOGY), help="rheology.json whose nu gives h_flow of u_b")
    ap.add_argument("--calibration", default=str(CALIBRATION_TABLE),
                    help="the calibration's ensemble table (its quoted errors)")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    com, prof = find_cases(a.results_dir, a.scenes)
    if not com:
        print(f"no com.h5 under {a.results_dir}/{{{','.join(a.scenes or [SCENE_PREFIX + '*'])}}}/*/", file=sys.stderr)
        return 1
    out = Path(a.out_dir)
    res = make_width_convergence(com, prof, *(out / OUT_NAMES[k] for k in ("csv", "md", "png", "json")),
                                 rheology=a.rheology, calibration=a.calibration)
    for scene, s in res["scenes"].items():
        print(f"{scene}: n per width {s['n_seeds']}; 48 vs 96 d: "
              f"{_pct(s['systematic_48_vs_96_pct'], s['systematic_48_vs_96_half95_pct'])} "
              f"({s['systematic_48_vs_96_verdict']}; {s['systematic_vs_quoted_error']}); {s['convergence']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
