"""The threshold report: outcomes -> P(flow) tables, h_stop / h_start per angle, Pouliquen's law,
the flow rule on the Figure 3 plateaus and steady calibration flows, and the figure.

Outputs (keys of ``paths`` in :func:`write_report`; docs/threshold.md says what each holds):
cases, points, thresholds, flow_rule_cases (CSV), fits (JSON), summary (Markdown), figure (PNG).
"""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np

from analysis.post.threshold import read_outcomes, write_csv
from analysis.science import threshold as thr

LABEL = {"stop": "h_stop", "start": "h_start"}


def _read_csv(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def points_table(rows: list[dict]) -> list[dict]:
    """P(flow) per (protocol, theta, nominal h): counts, fraction, binomial standard error."""
    out = []
    keys = sorted({(r["protocol"], r["theta"], r["h_d"]) for r in rows})
    for protocol, theta, h_d in keys:
        sel = [r for r in rows if (r["protocol"], r["theta"], r["h_d"]) == (protocol, theta, h_d)]
        n, k = len(sel), sum(int(r["flowing"]) for r in sel)
        p = k / n
        out.append({"protocol": protocol, "theta": theta, "h_d": h_d, "n": n, "n_flowing": k, "p_flow": p,
                    "p_flow_se": math.sqrt(p * (1 - p) / n),
                    "h_measured_mean_d": float(np.mean([r["h_measured_d"] for r in sel])),
                    "seeds": " ".join(str(r["seed"]) for r in sorted(sel, key=lambda r: r["seed"]))})
    return out


def thresholds_table(rows: list[dict]) -> list[dict]:
    """The logistic fit of flowing against the nominal thickness h_d, per (protocol, theta).

    h_d is the grains' area per unit width over 0.80 (analysis.dem.packing.NU_SETTLED_GUESS): the
    mass per unit area, exact; the thickness measured on the settled layer (h_measured_d, recorded)
    agrees within 0.3 d from 4 d up, and overestimates thinner layers (its bulk fraction is taken
    from the middle half of a layer two or three grains thick)."""
    out = []
    for protocol, theta in sorted({(r["protocol"], r["theta"]) for r in rows}):
        sel = [r for r in rows if (r["protocol"], r["theta"]) == (protocol, theta)]
        fit = thr.logistic_fit([r["h_d"] for r in sel], [int(r["flowing"]) for r in sel])
        out.append({"protocol": protocol, "threshold": LABEL[protocol], "theta": theta, "n": fit["n"],
                    "n_flowing": fit["n_flowing"], "h50_d": fit["h50"], "h50_se_d": fit["h50_se"],
                    "width_d": fit["s"], "width_se_d": fit["s_se"], "separated": fit["separated"],
                    "resolved": fit["resolved"], "converged": fit["converged"], "note": fit["note"]})
    return out


def _pouliquen(thresholds: list[dict], protocol: str) -> dict | None:
    sel = [t for t in thresholds if t["protocol"] == protocol and t["resolved"]]
    if len(sel) < 4:
        return None
    return thr.pouliquen_fit([t["theta"] for t in sel], [t["h50_d"] for t in sel], [t["h50_se_d"] for t in sel])


def steady_flows(fig3_rows: list[dict], calibration_rows: list[dict], d: float, g: float) -> list[dict]:
    """The steady flows of the flow rule: Figure 3 plateaus (seed means of the velocity at the
    end of each run, followed until steady; nominal h = h_d d) and the steady calibration flows
    (v_COM over the steady window); both at the nominal thickness h = h_d d, as the thresholds."""
    out = []
    for r in fig3_rows:
        h = float(r["h_d"]) * d
        u, se = float(r["v_dem_end_mean"]), float(r["v_dem_end_sem"])
        out.append({"source": "fig3_ensemble.csv", "scene": r["scene"], "case": r["group"], "theta": float(r["theta"]),
                    "h_d": float(r["h_d"]), "h_m": h, "thickness": "nominal", "u": u, "u_se": se,
                    "n_seeds": int(r["n_seeds"])})
    for r in calibration_rows:
        h = float(r["h_d"]) * d
        out.append({"source": "calibration_cases.csv", "scene": r["scene"], "case": r["case"], "theta": float(r["theta"]),
                    "h_d": float(r["h_d"]), "h_m": h, "thickness": "nominal", "u": float(r["v_com_final"]),
                    "u_se": float(r["v_com_time_sem"]), "n_seeds": 1})
    for f in out:
        f["Fr"] = float(thr.froude(f["u"], f["h_m"], f["theta"], g))
        f["Fr_se"] = float(thr.froude(f["u_se"], f["h_m"], f["theta"], g))
    return out


def _h_stop_of(theta: float, thresholds: list[dict], pq: dict | None) -> tuple[float, float, str]:
    """h_stop [d], its error and where it comes from, at angle ``theta``: the logistic h50 of that
    angle when resolved; else Pouliquen's law inside the range of resolved angles (error by the
    delta method on its covariance); else none (extrapolation is not used)."""
    direct = [t for t in thresholds if t["protocol"] == "stop" and t["resolved"] and abs(t["theta"] - theta) < 1e-9]
    if direct:
        return direct[0]["h50_d"], direct[0]["h50_se_d"], "logistic h50 at this angle"
    measured = [t["theta"] for t in thresholds if t["protocol"] == "stop" and t["resolved"]]
    if not measured or not min(measured) <= theta <= max(measured):
        return math.nan, math.nan, "none: angle outside the measured h_stop (no extrapolation)"
    if pq is None:
        return math.nan, math.nan, "none: no Pouliquen fit to interpolate"
    if not pq.get("constrained", True):
        return math.nan, math.nan, "none: Pouliquen's law not constrained by the thresholds"
    p = np.array([pq["theta1"], pq["theta2"], pq["L"]])
    h = float(thr.pouliquen_h(theta, *p))
    steps = np.diag(1e-4 * np.maximum(np.abs(p), 1e-3))
    grad = np.array([(thr.pouliquen_h(theta, *(p + e)) - thr.pouliquen_h(theta, *(p - e))) / (2 * e[i])
                     for i, e in enumerate(steps)])
    return h, float(math.sqrt(max(grad @ np.asarray(pq["cov"]) @ grad, 0.0))), "Pouliquen's law (interpolated)"


def one_angle_rule(flows: list[dict], thresholds: list[dict]) -> dict | None:
    """At the angle with the most steady flows: Fr = a h_d - Gamma (weighted least squares), so that
    beta = a h_stop(theta); with h_stop only bracketed (:func:`h_stop_bracket`), beta is too:
    [a h_lo, a h_hi].  None with fewer than 3 flows at any one angle."""
    angles = sorted({f["theta"] for f in flows}, key=lambda t: -sum(f["theta"] == t for f in flows))
    sel = [f for f in flows if f["theta"] == angles[0]] if angles else []
    if len(sel) < 3:
        return None
    fit = thr.line_fit([f["h_d"] for f in sel], [f["Fr"] for f in sel], [f["Fr_se"] for f in sel])
    lo, hi = h_stop_bracket(angles[0], thresholds)
    return {"theta": angles[0], "slope_per_d": fit["a"], "slope_per_d_se": fit["a_se"], "Gamma": -fit["c"],
            "Gamma_se": fit["c_se"], "chi2": fit["chi2"], "dof": fit["dof"], "n": fit["n"],
            "h_stop_min_d": lo, "h_stop_max_d": hi, "beta_min": fit["a"] * lo, "beta_max": fit["a"] * hi,
            "cases": [f["source"] + ":" + f["case"] for f in sel]}


def h_stop_bracket(theta: float, thresholds: list[dict]) -> tuple[float, float]:
    """Bounds [d] on h_stop(theta) from the resolved h_stop of the nearest measured angles on either
    side, h_stop falling with theta: (h50 of the nearest steeper angle or 0, h50 of the nearest
    gentler angle or inf), each widened by two standard errors; (nan, nan) without any."""
    res = [t for t in thresholds if t["protocol"] == "stop" and t["resolved"]]
    if not res:
        return math.nan, math.nan
    steeper = [t for t in res if t["theta"] >= theta - 1e-9]
    gentler = [t for t in res if t["theta"] <= theta + 1e-9]
    lo = min(steeper, key=lambda t: t["theta"]) if steeper else None
    hi = max(gentler, key=lambda t: t["theta"]) if gentler else None
    return (max(lo["h50_d"] - 2 * lo["h50_se_d"], 0.0) if lo else 0.0,
            hi["h50_d"] + 2 * hi["h50_se_d"] if hi else math.inf)


def flow_rule(flows: list[dict], thresholds: list[dict], pq_stop: dict | None) -> tuple[tuple, list[dict]]:
    """Every flow's h / h_stop and, when at least three flows qualify, the flow-rule fit on those
    at h >= 3 h_stop whose h_stop is measured (:func:`_h_stop_of`); ((fit or None, reason), table)."""
    hs = [_h_stop_of(f["theta"], thresholds, pq_stop) for f in flows]
    try:
        fit = thr.flow_rule_fit([f["h_d"] for f in flows], [f["theta"] for f in flows], [f["Fr"] for f in flows],
                                [f["Fr_se"] for f in flows], [h[0] for h in hs], [h[1] for h in hs])
        used, reason = fit["used"], ""
    except ValueError as exc:
        fit, used, reason = None, [False] * len(flows), str(exc)
    table = []
    for f, (h_stop, h_stop_se, source), in_fit in zip(flows, hs, used):
        x = f["h_d"] / h_stop if h_stop > 0 else math.nan
        lo, hi = h_stop_bracket(f["theta"], thresholds)
        if not math.isfinite(x):
            regime = "h_stop not measured at this angle"
        elif x >= thr.H_OVER_HSTOP_MIN:
            regime = "h >= 3 h_stop"
        else:
            regime = "h < 3 h_stop (near the threshold)"
        table.append({**{k: f[k] for k in ("source", "scene", "case", "theta", "h_d", "thickness", "n_seeds",
                                           "u", "u_se", "Fr", "Fr_se")},
                      "h_stop_d": h_stop, "h_stop_se_d": h_stop_se, "h_stop_from": source, "h_over_hstop": x,
                      "h_over_hstop_se": x * h_stop_se / h_stop if math.isfinite(x) else math.nan,
                      # bounds from the neighbouring measured angles (h_stop falls with theta), 2 sigma
                      "h_over_hstop_min": f["h_d"] / hi if hi > 0 else math.nan,
                      "h_over_hstop_max": f["h_d"] / lo if lo > 0 else math.inf,
                      "in_fit": bool(in_fit), "Fr_rule": fit["beta"] * x - fit["Gamma"] if fit else math.nan,
                      "regime": regime})
    return (fit, reason), table


def figure(points, thresholds, fits, flow_table, path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, protocol in zip(axes[0], ("stop", "start")):
        for theta in sorted({p["theta"] for p in points if p["protocol"] == protocol}):
            sel = sorted((p for p in points if p["protocol"] == protocol and p["theta"] == theta),
                         key=lambda p: p["h_d"])
            ax.errorbar([p["h_d"] for p in sel], [p["p_flow"] for p in sel],
                               yerr=[p["p_flow_se"] for p in sel], marker="o", capsize=2, label=f"{theta:g}°")
        ax.set(xlabel="h [d] (nominal: grain area per width / 0.80)", ylabel="P(flowing)",
               title=f"{LABEL[protocol]}: {'from a flow at theta_prep' if protocol == 'stop' else 'tilted from rest'}")
        ax.legend(fontsize=8)
    ax = axes[1, 0]
    for protocol, marker in (("stop", "o"), ("start", "s")):
        sel = [t for t in thresholds if t["protocol"] == protocol and t["resolved"]]
        if not sel:
            continue
        ax.errorbar([t["theta"] for t in sel], [t["h50_d"] for t in sel], yerr=[t["h50_se_d"] for t in sel],
                    ls="none", marker=marker, capsize=2, label=LABEL[protocol])
        pq = fits.get(f"pouliquen_{protocol}")
        if pq:  # over the measured angles only; dashed when the fit is not constrained
            th = np.linspace(min(t["theta"] for t in sel), max(t["theta"] for t in sel), 200)
            ax.plot(th, thr.pouliquen_h(th, pq["theta1"], pq["theta2"], pq["L"]), "-" if pq["constrained"] else "--",
                    label=f"Pouliquen fit, {LABEL[protocol]}" + ("" if pq["constrained"] else " (not constrained)"))
    ax.set(xlabel="theta [deg]", ylabel="threshold thickness [d]", yscale="log")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    finite = [f for f in flow_table if math.isfinite(f["h_over_hstop"])]
    if finite and fits.get("flow_rule"):
        for used, marker in ((True, "o"), (False, "x")):
            sel = [f for f in finite if f["in_fit"] is used]
            ax.errorbar([f["h_over_hstop"] for f in sel], [f["Fr"] for f in sel],
                        xerr=[f["h_over_hstop_se"] for f in sel], yerr=[f["Fr_se"] for f in sel], ls="none",
                        marker=marker, capsize=2,
                        label="fitted (h ≥ 3 h_stop, measured angle)" if used else "not fitted")
        rule = fits["flow_rule"]
        x = np.linspace(0, max(f["h_over_hstop"] for f in finite) * 1.05, 50)
        ax.plot(x, rule["beta"] * x - rule["Gamma"], "-", label=f"Fr = {rule['beta']:.3g} h/h_stop − {rule['Gamma']:.3g}")
        ax.plot(x, thr.POULIQUEN_BETA_GLASS * x, ":", label="Pouliquen (1999), glass beads: 0.136 h/h_stop")
        ax.set(xlabel="h / h_stop(theta)", ylabel="Fr = u / sqrt(g h cos theta)")
        ax.legend(fontsize=8)
    elif fits.get("flow_rule_one_angle"):
        one = fits["flow_rule_one_angle"]
        for src, marker in (("fig3_ensemble.csv", "o"), ("calibration_cases.csv", "s")):
            sel = [f for f in flow_table if f["source"] == src]
            ax.errorbar([f["h_d"] for f in sel], [f["Fr"] for f in sel], yerr=[f["Fr_se"] for f in sel], ls="none",
                        marker=marker, capsize=2, label=f"{src} (θ = " + ", ".join(
                            f"{t:g}" for t in sorted({f['theta'] for f in sel})) + "°)")
        x = np.linspace(0, max(f["h_d"] for f in flow_table) * 1.05, 50)
        ax.plot(x, one["slope_per_d"] * x - one["Gamma"], "-", label=f"fit at {one['theta']:g}°")
        for h_stop in (one["h_stop_min_d"], one["h_stop_max_d"]):
            if 0 < h_stop < np.inf:
                ax.plot(x, thr.POULIQUEN_BETA_GLASS * x / h_stop, ":",
                        label=f"0.136 h/h_stop, h_stop = {h_stop:.3g} d (bound at {one['theta']:g}°)")
        ax.set(xlabel="h [d]", ylabel="Fr = u / sqrt(g h cos theta)",
               title="flow rule: h_stop only bracketed")
        ax.legend(fontsize=7)
    fig.tight_layout()
    tmp = Path(path).with_name(f".{Path(path).name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def _md_table(rows, columns, fmt="{:.3g}") -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = [fmt.format(r[c]) if isinstance(r[c], float) else str(r[c]) for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_md(thresholds, fits, flow_table) -> str:
    parts = ["# Flow thresholds and the flow rule (generated by analysis.science.threshold_report)", "",
             "Logistic fits of the outcome against the nominal thickness h_d (Firth's penalty; `separated`: "
             "some h splits the outcomes perfectly, h50 is then bracketed by the data).", "",
             _md_table(thresholds, ["threshold", "theta", "n", "n_flowing", "h50_d", "h50_se_d", "width_d",
                                    "separated", "resolved", "note"]), ""]
    for protocol in ("stop", "start"):
        pq = fits.get(f"pouliquen_{protocol}")
        if pq:
            parts.append(f"Pouliquen's law for {LABEL[protocol]}: theta1 = {pq['theta1']:.3g} ± {pq['theta1_se']:.2g}°, "
                         f"theta2 = {pq['theta2']:.3g} ± {pq['theta2_se']:.2g}°, L = {pq['L']:.3g} ± {pq['L_se']:.2g} d "
                         f"(chi2 = {pq['chi2']:.3g}, dof {pq['dof']})"
                         + ("." if pq["constrained"] else ": NOT CONSTRAINED (a parameter at its bound or its "
                                                          "error above its value); not used to interpolate."))
        else:
            parts.append(f"Pouliquen's law for {LABEL[protocol]}: not fitted (fewer than 4 angles with a resolved threshold).")
    rule = fits.get("flow_rule")
    if not rule and "flow_rule_not_fitted" in fits:
        parts += ["", f"Flow rule: not fitted ({fits['flow_rule_not_fitted']})."]
    if flow_table:
        parts += ["", _md_table(flow_table, ["source", "case", "theta", "h_d", "h_stop_d", "h_stop_from", "h_over_hstop",
                                             "h_over_hstop_min", "h_over_hstop_max", "Fr", "Fr_rule", "regime"])]
    one = fits.get("flow_rule_one_angle")
    if one:
        parts += ["", f"At {one['theta']:g}° ({one['n']} steady flows): Fr = {one['slope_per_d']:.3g} ± "
                      f"{one['slope_per_d_se']:.2g} h/d − ({one['Gamma']:.3g} ± {one['Gamma_se']:.2g}) "
                      f"(chi2 = {one['chi2']:.3g}, dof {one['dof']}); with h_stop between {one['h_stop_min_d']:.3g} and "
                      f"{one['h_stop_max_d']:.3g} d, beta = slope x h_stop lies between {one['beta_min']:.3g} and "
                      f"{one['beta_max']:.3g}."]
    if rule:
        parts += ["", f"Flow rule on {rule['n_used']} steady flows with h ≥ 3 h_stop: beta = {rule['beta']:.3g} ± "
                      f"{rule['beta_se_total']:.2g}, Gamma = {rule['Gamma']:.3g} ± {rule['Gamma_se_total']:.2g} "
                      f"(errors: the flows' and h_stop's in quadrature; chi2 = {rule['chi2']:.3g}, dof {rule['dof']}); "
                      f"Pouliquen (1999), glass beads: beta = {thr.POULIQUEN_BETA_GLASS}, Gamma = 0."]
    return "\n".join(parts) + "\n"


def _atomic_text(path, text: str) -> None:
    tmp = Path(path).with_name(f".{Path(path).name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def run_costs(benchmark_paths) -> dict:
    """Sums over the LAMMPS rules' snakemake benchmark files (those that exist): wall time [s] and
    CPU time [s] of each whole job (LAMMPS and its Python launcher), and how many were found."""
    wall = cpu = 0.0
    found = 0
    for path in benchmark_paths:
        if not Path(path).exists():
            continue
        rows = _read_csv_tsv(path)
        if rows:
            found += 1
            wall += float(rows[-1]["s"])
            cpu += float(rows[-1]["cpu_time"])
    return {"jobs_with_benchmark": found, "run_wall_s_total": wall, "run_cpu_s_total": cpu}


def _read_csv_tsv(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh, delimiter="\t"))


def write_report(outcome_paths, fig3_csv, calibration_csv, paths: dict, d: float | None = None,
                 g: float | None = None, benchmarks=(), predicted_cpu_s: float | None = None) -> dict:
    """Every output of the report (``paths``: cases, points, thresholds, flow_rule_cases, fits,
    summary, figure); returns the fits.  ``d`` [m] and ``g`` [m/s^2]: the runs' own by default;
    ``benchmarks``: the runs' snakemake benchmark files (their costs go into the fits' JSON), and
    ``predicted_cpu_s``: the cost model's upper bound of all the runs (recorded beside them)."""
    rows = read_outcomes(outcome_paths)
    if not rows:
        raise ValueError("threshold report: no outcomes")
    first = json.loads(Path(outcome_paths[0]).read_text())
    d, g = d or float(first["d"]), g or float(first["g"])
    rows.sort(key=lambda r: (r["protocol"], r["theta"], r["h_d"], r["seed"]))
    points, thresholds = points_table(rows), thresholds_table(rows)
    fits: dict = {"pouliquen_stop": _pouliquen(thresholds, "stop"), "pouliquen_start": _pouliquen(thresholds, "start")}
    flow_table: list[dict] = []
    if any(t["protocol"] == "stop" and t["resolved"] for t in thresholds):
        flows = steady_flows(_read_csv(fig3_csv), _read_csv(calibration_csv), d, g)
        (rule, reason), flow_table = flow_rule(flows, thresholds, fits["pouliquen_stop"])
        if rule:
            fits["flow_rule"] = {k: v for k, v in rule.items() if k not in ("h_over_hstop", "used")}
        else:  # too few flows at h >= 3 h_stop: said, not hidden
            fits["flow_rule_not_fitted"] = reason
        fits["flow_rule_one_angle"] = one_angle_rule(flows, thresholds)
    fits["pouliquen_beta_glass"] = thr.POULIQUEN_BETA_GLASS
    fits["n_runs"] = len(rows)
    fits["lammps_loop_s_total"] = float(sum(r["loop_s"] for r in rows))
    fits.update(run_costs(benchmarks), predicted_cpu_s_upper_bound=predicted_cpu_s)
    write_csv(rows, paths["cases"])
    write_csv(points, paths["points"])
    write_csv(thresholds, paths["thresholds"])
    write_csv(flow_table, paths["flow_rule_cases"], columns=list(flow_table[0]) if flow_table else ["source"])
    _atomic_text(paths["fits"], json.dumps(fits, indent=1, sort_keys=True) + "\n")
    _atomic_text(paths["summary"], summary_md(thresholds, fits, flow_table))
    figure(points, thresholds, fits, flow_table, paths["figure"])
    return fits
