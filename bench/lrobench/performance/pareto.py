"""Run time against error: cheaper numerics against the paper's, seed by seed from one packing.

Every fidelity of the study flows from the *same* settled packing as the reference
(settled once per seed with the reference fidelity), so the difference between a
fidelity and the reference is paired: for seed s,

    r_s = mean_t (v_X,s(t) - v_ref,s(t)) / mean_t v_ref,s(t)     (time-mean over 0 <= t <= T)

and the study reports the mean of r_s over seeds with its standard error (std / sqrt n),
the same for v_COM at t = T, the relative L2 distance of the two curves, and the
flow CPU time (LAMMPS user + sys) measured in the same suite run.  A difference is
*resolved* when |mean| > 2 SE; a fidelity is *within tolerance* when
|mean| + 2 SE <= tolerance (helpers shared with the validation study:
:mod:`lrobench.performance.paired`).
"""
from __future__ import annotations

import json
import math

from lrobench.performance.paired import common_span, pct, velocity_difference, verdicts
from lrobench.tables import machine, mean_se, write_csv, write_text

RUN_COLUMNS = ["fidelity", "E", "dt_factor", "pair_style", "seed", "h_d", "width_d", "theta", "atoms", "steps",
               "sim_s", "cpu_s", "loop_s", "wall_s", "max_overlap_d", "v_end", "v_mean", "dv_end", "dv_mean",
               "rel_dv_mean", "rel_l2", "cpu_ratio", "date", "machine", "lammps"]
COLUMNS = ["fidelity", "E", "dt_factor", "pair_style", "n_seeds", "cpu_s", "cpu_s_se", "cpu_ratio",
           "cpu_ratio_se", "v_end", "v_end_se", "dv_end", "dv_end_se", "rel_dv_mean", "rel_dv_mean_se",
           "rel_l2", "rel_l2_se", "max_overlap_d", "resolved", "within_tolerance", "on_front",
           "is_reference", "is_default", "tolerance", "duration_s", "date", "machine", "lammps"]


def paired_rows(records: list[dict], reference: str) -> list[dict]:
    """One row per (fidelity, seed), each compared with the reference run of its seed."""
    rows = []
    for rec in records:
        runs = {r["fidelity"]: r for r in rec["flows"]}
        if reference not in runs:
            raise ValueError(f"packing {rec['settle']['packing']}: no reference run ({reference})")
        t_end = common_span(runs.values())
        for fid, r in runs.items():
            rows.append({
                **{k: r[k] for k in ("fidelity", "E", "dt_factor", "pair_style", "seed", "h_d", "width_d", "theta",
                                     "atoms", "steps", "sim_s", "cpu_s", "loop_s", "wall_s", "max_overlap_d",
                                     "date")},
                "lammps": r["lammps_version"], "machine": machine(),
                **velocity_difference(r, runs[reference], t_end),
                "cpu_ratio": runs[reference]["cpu_s"] / r["cpu_s"], "t_end": t_end,
            })
    return rows


def summary_rows(rows: list[dict], reference: str, default: str, tolerance: float) -> list[dict]:
    """One row per fidelity: means over seeds with standard errors, front and verdicts."""
    out = []
    for fid in dict.fromkeys(r["fidelity"] for r in rows):
        rs = [r for r in rows if r["fidelity"] == fid]
        s = {k: rs[0][k] for k in ("fidelity", "E", "dt_factor", "pair_style", "machine", "lammps")}
        s["n_seeds"] = len(rs)
        for key in ("cpu_s", "cpu_ratio", "v_end", "dv_end", "rel_dv_mean", "rel_l2"):
            s[key], s[f"{key}_se"] = mean_se(r[key] for r in rs)
        s["max_overlap_d"] = max(r["max_overlap_d"] for r in rs)
        s["duration_s"] = min(r["t_end"] for r in rs)
        s["date"] = max(r["date"] for r in rs)
        s["is_reference"], s["is_default"] = fid == reference, fid == default
        s["tolerance"] = tolerance
        if fid == reference:
            s.update(resolved=False, within_tolerance=True)
        else:
            s.update(verdicts(s["rel_dv_mean"], s["rel_dv_mean_se"], tolerance))
        out.append(s)
    # Pareto front over (CPU, |paired time-mean difference|): not beaten on both at once.
    err = {s["fidelity"]: abs(s["rel_dv_mean"]) if not s["is_reference"] else 0.0 for s in out}
    for s in out:
        f = s["fidelity"]
        s["on_front"] = not any(o["cpu_s"] <= s["cpu_s"] and err[o["fidelity"]] <= err[f]
                                and (o["cpu_s"] < s["cpu_s"] or err[o["fidelity"]] < err[f]) for o in out)
    return sorted(out, key=lambda s: -s["cpu_s"])


def markdown(summary: list[dict]) -> str:
    """The summary as a Markdown table (pareto.md)."""
    ref = next(s for s in summary if s["is_reference"])
    lines = [
        f"Flow of a {ref['duration_s']:.3g} s run, {summary[0]['n_seeds']} seeds, every fidelity from the reference's "
        f"settled packing of each seed; ± = standard error over seeds; machine: {ref['machine']}; "
        f"LAMMPS {ref['lammps']}; measured up to {max(s['date'] for s in summary)}.",
        "",
        "| fidelity | E [Pa] | dt_factor | pair style | flow CPU [s] | less CPU than reference | "
        "v_COM(T) [m/s] | paired Δ time-mean v_COM | paired Δ v_COM(T) [m/s] | rel. L2 | max overlap [d] | "
        "resolved | within tolerance |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        mark = " (reference)" if s["is_reference"] else (" (default)" if s["is_default"] else "")
        lines.append(
            f"| {s['fidelity']}{mark} | {s['E']:.3g} | {s['dt_factor']:g} | {s['pair_style']} | "
            f"{s['cpu_s']:.1f} ± {s['cpu_s_se']:.1f} | {s['cpu_ratio']:.1f}× | {s['v_end']:.3f} ± {s['v_end_se']:.3f} | "
            f"{pct(s['rel_dv_mean'], s['rel_dv_mean_se'])} | {s['dv_end']:+.4f} ± {s['dv_end_se']:.4f} | "
            f"{s['rel_l2']:.4f} | {s['max_overlap_d']:.4f} | {s['resolved']} | {s['within_tolerance']} |")
    lines += ["", f"Tolerance on the paired time-mean difference: {100 * summary[0]['tolerance']:g} % "
              "(within tolerance = |mean| + 2 SE below it; resolved = |mean| > 2 SE)."]
    return "\n".join(lines) + "\n"


def plot(summary: list[dict], path) -> None:
    """pareto.png: flow CPU against the paired time-mean difference (± 1 SE)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for s in summary:
        c = "tab:red" if s["is_reference"] else ("tab:green" if s["is_default"] else "tab:blue")
        se = 0.0 if not math.isfinite(s["rel_dv_mean_se"]) else 100 * s["rel_dv_mean_se"]
        ax.errorbar(s["cpu_s"], 100 * s["rel_dv_mean"], yerr=se, fmt="o", color=c, capsize=3)
        ax.annotate(s["fidelity"], (s["cpu_s"], 100 * s["rel_dv_mean"]), fontsize=7, xytext=(4, 3),
                    textcoords="offset points")
    tol = 100 * summary[0]["tolerance"]
    ax.axhspan(-tol, tol, color="0.9", zorder=0, label=f"tolerance ± {tol:g} %")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("flow CPU per case [s] (LAMMPS user + sys)")
    ax.set_ylabel("paired Δ time-mean v_COM vs reference [%]")
    ax.set_title("red = reference (paper's numerics), green = default", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = f"{path}.tmp.png"
    fig.savefig(tmp, dpi=130)
    plt.close(fig)
    import os

    os.replace(tmp, path)


def pareto_tables(records, runs_csv, csv, md, png, reference: str, fidelities, default: str, tolerance: float,
                  log=None) -> None:
    """Snakemake step: pareto_runs.csv, pareto.csv, pareto.md and pareto.png from the run records."""
    recs = [json.loads(open(p).read()) for p in records]
    rows = paired_rows(recs, reference)
    missing = set(fidelities) - {r["fidelity"] for r in rows}
    if missing:
        raise ValueError(f"pareto: no runs of {sorted(missing)}")
    write_csv(runs_csv, rows, RUN_COLUMNS)
    summary = summary_rows(rows, reference, default, tolerance)
    write_csv(csv, summary, COLUMNS)
    write_text(md, markdown(summary))
    plot(summary, png)
