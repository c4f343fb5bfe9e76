"""Does the grains' friction explain why the column collapse runs further than the published fits?

The project's collapses (docs/spreading.md) reproduce the two regimes of the normalised
runout (L_f - L_i)/L_i = lambda a (short columns) and kappa a^(2/3) (tall columns) but not
their prefactors: lambda and kappa lie above those of Lube et al. (2005).  This module tests
the simplest explanation, a prefactor inversely proportional to an effective friction
coefficient mu_eff, with the project's own friction numbers, measured independently of the
collapse (plane shear, incline, flow thresholds), against the friction of the experiments'
materials.

The sliding-block picture (stated in docs/spreading.md, "Why the prefactors differ"): a mass
whose centre of mass (COM) falls by dy and which dissipates that energy by Coulomb friction
mu_eff on the base moves its COM by L_COM = dy / mu_eff.  At fixed deposit shape every length
of the deposit scales with L_COM, so lambda and kappa scale as 1/mu_eff and the ratio of two
materials' prefactors is the inverse ratio of their frictions,

    lambda_1 / lambda_2 = kappa_1 / kappa_2 = mu_2 / mu_1,

independent of a and of the geometric constant the block picture leaves open.  The block
model's absolute claim, L_COM = dy / mu_eff, is checked on the project's deposits:
``block_friction`` is the friction dy / L_COM the block picture needs to give the measured COM
displacement (from cases.csv: energy released per unit mass e = g dy [J/kg] and L_COM [m]).

Statistics: prefactors are mean +- 95 % Student-t intervals over seeds
(:func:`analysis.science.spreading.linear_prefactor`, ``prefactor_at``); a ratio's interval
is the prefactor's divided by the published value (taken as exact).  A predicted ratio is a
range (the frictions are ranges, not errors): verdict ``explained within the published
spread`` when the measured interval lies inside the predicted range, ``partly`` when the two
overlap, ``not explained`` when they are disjoint.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from analysis.post.h5io import atomic_path
from analysis.science.ensemble import mean_sem
from analysis.science.spreading import A_TALL, linear_prefactor, prefactor_at
from analysis.science.tables import plus_minus, strict_json, write_table

G = 9.81  # m/s^2, the decks' gravity
A_SHORT_MAX = 2.3  # short-column regime of Lube et al. (2005): a < 2.3

# Published prefactors (reference numbers, as in analysis.science.spreading).
PUBLISHED = {
    "Lube 2005": {"short": 1.2, "tall": 1.9, "kind": "quasi-2-D experiments (Phys. Rev. E 72, 041301)"},
    "Kumar 2015": {"short": 1.67, "tall": 2.5, "kind": "2-D DEM of disks (PhD thesis, Cambridge, ch. 4)"},
}

# The experiments' friction.  Lube et al. (2005) state their materials' friction angles in the
# paper, but the values are not in the stored text the project can cite; the range used is the
# generic one of Kleinhans et al. (2011, J. Geophys. Res. 116, E11004, abstract): time-averaged
# angles of repose of about 25 deg for rounded grains and about 40 deg for angular grains.
EXPERIMENT_ANGLE_DEG = (25.0, 40.0)


def mu_of_angle(theta_deg: float) -> float:
    """tan(theta) of an angle in degrees (a friction coefficient from an angle of repose)."""
    theta = float(theta_deg)
    if not 0.0 <= theta < 90.0:
        raise ValueError(f"an angle of repose must lie in [0, 90) deg, got {theta_deg!r}")
    return math.tan(math.radians(theta))


def project_frictions(paper_rheology: dict, shear_rheology: dict, threshold_fits: dict,
                      threshold_rows: list[dict], mu_gg: float) -> list[dict]:
    """The project grains' friction coefficients, each measured without the collapse.

    ``paper_rheology``: docs/paper/rheology.json (mu0 of the incline fit, ``mu0_err``);
    ``shear_rheology``: docs/plane_shear/rheology.json (mu_s of the saturating mu(I) form);
    ``threshold_fits``: docs/threshold/fits.json (``pouliquen_stop.theta2``, the stop angle of
    thick layers); ``threshold_rows``: docs/threshold/thresholds.csv rows (the steepest angle
    with a resolved h_start, where thin layers start); ``mu_gg``: the contact law's
    interparticle friction.  Rows: name, mu, mu_err (NaN when none), source."""
    nan = float("nan")
    try:
        mu0 = float(paper_rheology["mu0"])
        mu0_err = float(paper_rheology.get("mu0_err", nan))
        mu_s = float(shear_rheology["forms"]["saturating"]["fit"]["mu_s"])
        mu_s_err = float(shear_rheology["forms"]["saturating"]["fit_stderr"]["mu_s"])
        stop = threshold_fits["pouliquen_stop"]
        theta2, theta2_se = float(stop["theta2"]), float(stop["theta2_se"])
    except KeyError as err:
        raise ValueError(f"friction input lacks the key {err}: rheology.json needs mu0, plane-shear "
                         "rheology.json forms.saturating.fit.mu_s, threshold fits.json pouliquen_stop.theta2") from err
    starts = [float(r["theta"]) for r in threshold_rows
              if r.get("threshold") == "h_start" and str(r.get("resolved")) == "True"]
    if not starts:
        raise ValueError("thresholds.csv holds no resolved h_start row (threshold == 'h_start', resolved == True)")
    theta_start = max(starts)
    if not mu_gg >= 0.0:
        raise ValueError(f"mu_gg must be >= 0, got {mu_gg!r}")
    d_tan = math.radians(theta2_se) / math.cos(math.radians(theta2)) ** 2
    return [
        {"name": "mu0_incline", "mu": mu0, "mu_err": mu0_err,
         "source": "mu(I) fit of the incline flows, mu0 (docs/paper/rheology.json)"},
        {"name": "mu_s_plane_shear", "mu": mu_s, "mu_err": mu_s_err,
         "source": "saturating mu(I) of plane shear, mu_s (docs/plane_shear/rheology.json)"},
        {"name": "tan_theta_stop", "mu": mu_of_angle(theta2), "mu_err": d_tan,
         "source": f"stop angle of thick layers, theta2 = {theta2:.3g} deg (docs/threshold/fits.json; "
                   "Pouliquen's law not constrained as a whole)"},
        {"name": "tan_theta_start", "mu": mu_of_angle(theta_start), "mu_err": nan,
         "source": f"steepest angle with a resolved h_start, {theta_start:.3g} deg (docs/threshold/thresholds.csv)"},
        {"name": "mu_gg_contact", "mu": float(mu_gg), "mu_err": nan,
         "source": "interparticle (contact) friction of the contact law (config/collapse.yaml, analysis/dem/contact.py)"},
    ]


def macroscopic_range(frictions: list[dict]) -> tuple[float, float]:
    """(lowest, highest) macroscopic friction of the grains: every row but the contact's mu_gg."""
    mus = [f["mu"] for f in frictions if f["name"] != "mu_gg_contact"]
    if not mus:
        raise ValueError("no macroscopic friction among the rows (names other than 'mu_gg_contact')")
    return min(mus), max(mus)


def predicted_ratio(mu_pub: tuple[float, float], mu_proj: tuple[float, float]) -> tuple[float, float]:
    """Range of prefactor_project / prefactor_published the 1/mu_eff picture allows:
    (mu_pub_lo / mu_proj_hi, mu_pub_hi / mu_proj_lo)."""
    (p_lo, p_hi), (q_lo, q_hi) = sorted(map(float, mu_pub)), sorted(map(float, mu_proj))
    if p_lo <= 0.0 or q_lo <= 0.0:
        raise ValueError(f"friction coefficients must be > 0, got {mu_pub!r} and {mu_proj!r}")
    return p_lo / q_hi, p_hi / q_lo


def verdict(lo: float, hi: float, pred_lo: float, pred_hi: float) -> str:
    """Measured interval [lo, hi] against a predicted range [pred_lo, pred_hi] (module docstring)."""
    if not all(math.isfinite(v) for v in (lo, hi, pred_lo, pred_hi)):
        return "not resolved"
    if pred_lo <= lo and hi <= pred_hi:
        return "explained within the published spread"
    if hi < pred_lo or lo > pred_hi:
        return "not explained"
    return "partly"


def block_friction(energy_per_mass: float, L_com_m: float) -> float:
    """dy / L_COM = e / (g L_COM): the Coulomb friction for which the block picture gives the
    measured COM displacement L_COM [m] from the energy released per unit mass e [J/kg]."""
    if not L_com_m > 0.0:
        raise ValueError(f"L_com must be > 0 m, got {L_com_m!r}")
    return float(energy_per_mass) / (G * float(L_com_m))


def read_cases(path) -> list[dict]:
    """cases.csv rows with the numeric columns this module uses as floats."""
    out = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            row = dict(r)
            for k in ("L_i_d", "aspect", "aspect_measured", "runout_norm", "energy_per_mass", "L_com", "loop_s"):
                row[k] = float(r[k])
            out.append(row)
    if not out:
        raise ValueError(f"{path}: no cases")
    return out


def prefactor_rows(cases: list[dict], mu_proj: tuple[float, float], mu0: float, scene: str = "column") -> list[dict]:
    """One row per (regime, published source): the project's prefactor, its ratio to the
    published one, the ratio the 1/mu_eff picture predicts, the rescaled prefactors, the verdict."""
    rows = [c for c in cases if c["scene"] == scene]
    measured = {"short": linear_prefactor(rows, a_max=A_SHORT_MAX), "tall": prefactor_at(rows, a_min=A_TALL)}
    mu_exp = tuple(mu_of_angle(t) for t in EXPERIMENT_ANGLE_DEG)
    out = []
    for regime, m in measured.items():
        for source, pub in PUBLISHED.items():
            p = pub[regime]
            ratio, half = m["mean"] / p, m["ci"] / p
            row = {"scene": scene, "regime": regime, "source": source, "n": m["n"],
                   "prefactor": m["mean"], "prefactor_ci": m["ci"], "published": p,
                   "ratio": ratio, "ratio_ci": half, "ratio_lo": ratio - half, "ratio_hi": ratio + half,
                   "rescaled_project": m["mean"] * mu0, "rescaled_project_lo": m["mean"] * mu_proj[0],
                   "rescaled_project_hi": m["mean"] * mu_proj[1]}
            if source == "Lube 2005":
                lo, hi = predicted_ratio(mu_exp, mu_proj)
                row.update(mu_published_lo=mu_exp[0], mu_published_hi=mu_exp[1], predicted_lo=lo, predicted_hi=hi,
                           rescaled_published_lo=p * mu_exp[0], rescaled_published_hi=p * mu_exp[1],
                           verdict=verdict(row["ratio_lo"], row["ratio_hi"], lo, hi))
            else:  # Kumar's interparticle friction is not in the stored text: no prediction
                nan = float("nan")
                row.update(mu_published_lo=nan, mu_published_hi=nan, predicted_lo=nan, predicted_hi=nan,
                           rescaled_published_lo=nan, rescaled_published_hi=nan,
                           verdict="not tested (the DEM's friction is not in the stored text)")
            out.append(row)
    return out


def block_rows(cases: list[dict], mu0: float, scene: str = "column") -> list[dict]:
    """Per nominal a: the block picture's friction dy / L_COM (mean +- t interval over seeds)
    and the COM displacement the block picture predicts at mu0, over the measured one."""
    out = []
    for a in sorted({c["aspect"] for c in cases if c["scene"] == scene}):
        grp = [c for c in cases if c["scene"] == scene and c["aspect"] == a]
        mu_b = mean_sem([block_friction(c["energy_per_mass"], c["L_com"]) for c in grp])
        over = mean_sem([block_friction(c["energy_per_mass"], c["L_com"]) / mu0 for c in grp])
        out.append({"scene": scene, "aspect": a, "n": mu_b["n"], "mu_block": mu_b["mean"], "mu_block_ci": mu_b["ci"],
                    "L_com_block_over_measured": over["mean"], "L_com_block_over_measured_ci": over["ci"]})
    return out


def sweep_cost_s(cases: list[dict], n_frictions: int, scene: str = "column") -> float:
    """LAMMPS loop seconds of repeating ``scene`` (every a and seed, as measured in cases.csv)
    at ``n_frictions`` friction values."""
    if n_frictions < 1:
        raise ValueError(f"n_frictions must be >= 1, got {n_frictions!r}")
    return n_frictions * sum(c["loop_s"] for c in cases if c["scene"] == scene)


def analyse(cases: list[dict], frictions: list[dict], n_sweep: int = 2) -> dict:
    """Every result of the page's section as one JSON-ready dict (keys cited by docs value markers);
    ``n_sweep``: the new interparticle frictions of the proposed sweep (its cost, ``sweep_loop_s``)."""
    mu0 = next(f["mu"] for f in frictions if f["name"] == "mu0_incline")
    mu_proj = macroscopic_range(frictions)
    pre = prefactor_rows(cases, mu_proj, mu0)
    lube = {r["regime"]: r for r in pre if r["source"] == "Lube 2005"}
    short, tall = lube["short"], lube["tall"]
    diff = tall["ratio"] - short["ratio"]
    diff_ci = math.hypot(tall["ratio_ci"], short["ratio_ci"])
    res = {"frictions": frictions, "mu_project_lo": mu_proj[0], "mu_project_hi": mu_proj[1], "mu0": mu0,
           "experiment_angle_deg": list(EXPERIMENT_ANGLE_DEG), "prefactors": pre, "block": block_rows(cases, mu0),
           "ratio_tall_minus_short": diff, "ratio_tall_minus_short_ci": diff_ci,
           "ratio_tall_minus_short_resolved": bool(abs(diff) > diff_ci),
           "sweep_frictions": n_sweep, "sweep_loop_s": sweep_cost_s(cases, n_sweep)}
    for r in pre:  # flat keys for the docs' value markers
        key = f"{r['regime']}_{r['source'].split()[0].lower()}"
        for k in ("prefactor", "prefactor_ci", "ratio", "ratio_ci", "predicted_lo", "predicted_hi",
                  "rescaled_project", "rescaled_project_lo", "rescaled_project_hi",
                  "rescaled_published_lo", "rescaled_published_hi", "verdict"):
            res[f"{key}_{k}"] = r[k]
    for b in res["block"]:  # keys without dots (the docs' value markers split keys on dots)
        tag = f"{b['aspect']:g}".replace(".", "p")
        res[f"block_a{tag}"] = b["mu_block"]
        res[f"block_a{tag}_ci"] = b["mu_block_ci"]
    over = [b["L_com_block_over_measured"] for b in res["block"]]
    res["block_over_measured_lo"], res["block_over_measured_hi"] = min(over), max(over)
    res["sweep_loop_min"] = res["sweep_loop_s"] / 60.0
    res["column_loop_min"] = sweep_cost_s(cases, 1) / 60.0
    for f in frictions:
        res[f"mu_{f['name']}"] = f["mu"]
    res["verdict_lube"] = overall_verdict(short["verdict"], tall["verdict"], res["ratio_tall_minus_short_resolved"])
    return res


def overall_verdict(short: str, tall: str, regimes_differ: bool) -> str:
    """The two regimes' verdicts combined: the 1/mu_eff picture predicts one ratio for both
    regimes, so a resolved difference between them caps the verdict at ``partly``; otherwise
    the common verdict, or ``partly`` when they differ."""
    if short == tall and not regimes_differ:
        return short
    if "not explained" == short == tall:
        return "not explained"
    return "partly"


def write_outputs(res: dict, out_dir) -> None:
    """prefactor_friction.{csv,md,json} in ``out_dir`` (atomic writes)."""
    out_dir = Path(out_dir)
    csv_path, md_path, json_path = (out_dir / f"prefactor_friction.{e}" for e in ("csv", "md", "json"))
    md_rows = [{"regime": r["regime"], "published": f"{r['published']:g} ({r['source']})", "seeds": r["n"],
                "project prefactor": plus_minus(r["prefactor"], r["prefactor_ci"]),
                "ratio": plus_minus(r["ratio"], r["ratio_ci"]),
                "1/mu_eff predicts": (f"{r['predicted_lo']:.3g}–{r['predicted_hi']:.3g}"
                                      if math.isfinite(r["predicted_lo"]) else "—"),
                "verdict": r["verdict"]} for r in res["prefactors"]]
    fr = "; ".join(f"{f['name']} = {f['mu']:.3g}" for f in res["frictions"])
    blk = "; ".join(f"a = {b['aspect']:g}: {plus_minus(b['mu_block'], b['mu_block_ci'])}" for b in res["block"])
    notes = [
        "# Collapse prefactors against the grains' friction (generated by analysis.science.collapse_friction)",
        "",
        f"Project frictions (measured without the collapse): {fr}. Macroscopic range "
        f"{res['mu_project_lo']:.3g}–{res['mu_project_hi']:.3g} (mu_gg excluded).",
        f"Experiments: tan of {EXPERIMENT_ANGLE_DEG[0]:g}–{EXPERIMENT_ANGLE_DEG[1]:g} deg (generic angles of repose, "
        "Kleinhans et al. 2011); Lube et al.'s own values are not in the stored text.",
        "Ratio = project prefactor / published (95 % Student-t interval over seeds); the 1/mu_eff picture predicts "
        "mu_published / mu_project over the two ranges.",
        f"Block picture's friction dy/L_COM of the column scene: {blk}; mu0 = {res['mu0']:.3g}.",
        f"Ratio tall minus short (Lube): {plus_minus(res['ratio_tall_minus_short'], res['ratio_tall_minus_short_ci'])}"
        f" ({'resolved' if res['ratio_tall_minus_short_resolved'] else 'not resolved'}).",
        "",
    ]
    notes.append(f"Verdict against Lube et al. (2005), both regimes: {res['verdict_lube']}. Columns shown: "
                 f"{len(md_rows[0])}; every column is in `prefactor_friction.csv`.")
    notes.append("")
    cols = list(res["prefactors"][0].keys())
    with atomic_path(csv_path) as tmp:
        write_table(res["prefactors"], csv_path=tmp, columns=cols)
    with atomic_path(md_path) as tmp:
        write_table(md_rows, md_path=tmp, notes=notes)
    with atomic_path(json_path) as tmp:
        Path(tmp).write_text(json.dumps(strict_json(res), indent=1, sort_keys=True, allow_nan=False) + "\n")


def config_mu_gg(config_path) -> float:
    """``material.mu_gg`` of the collapse config (the contact law's interparticle friction)."""
    import yaml

    cfg = yaml.safe_load(Path(config_path).read_text()) or {}
    try:
        return float(cfg["material"]["mu_gg"])
    except (KeyError, TypeError) as err:
        raise ValueError(f"{config_path}: material.mu_gg missing (the collapse's contact friction)") from err


def main(docs="docs", config="config/collapse.yaml") -> dict:
    """Read the tracked inputs under ``docs`` and ``config`` and write docs/spreading/prefactor_friction.*."""
    docs = Path(docs)
    mu_gg = config_mu_gg(config)
    with open(docs / "threshold" / "thresholds.csv", newline="") as fh:
        th_rows = list(csv.DictReader(fh))
    frictions = project_frictions(json.loads((docs / "paper" / "rheology.json").read_text()),
                                  json.loads((docs / "plane_shear" / "rheology.json").read_text()),
                                  json.loads((docs / "threshold" / "fits.json").read_text()), th_rows, mu_gg)
    res = analyse(read_cases(docs / "spreading" / "cases.csv"), frictions)
    write_outputs(res, docs / "spreading")
    return res


if __name__ == "__main__":
    main()
