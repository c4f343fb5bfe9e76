"""Validation of cheap fidelities against the reference on several scenes, paired seed by seed.

For every scene of the study and every seed, the reference and each fidelity flow from
the *same* settled packing (settled once with ``settle_with``, by default the reference),
so the relative difference of a measure M,

    r_s = (M_fidelity,s - M_reference,s) / M_reference,s,

is paired: the seed-to-seed scatter of M largely cancels.  The measure depends on the scene:

* slope only: the time-mean v_COM over the common span [0, T] of the two runs (as the
  pareto study's ``rel_dv_mean``); second measure v_COM(T);
* slope + flat plane: the COM distance travelled until at rest, x_com(last) - x_com(first)
  (exact, the run ends at rest); second measure the time to rest; also the distance run
  on the flat plane alone (``r_flat``).

Per scene and fidelity (several fidelities of one scene are its time-step front):
mean of r_s over seeds ± standard error, *resolved* (|mean| > 2 SE),
*within tolerance* (|mean| + 2 SE <= tolerance), *resolution met* (SE <= resolution),
the reference's mean, and the standard error that as many *independent* seeds per
fidelity would give, sqrt(2) sd_ref / sqrt(n).  CPU is LAMMPS user + sys of each flow,
both fidelities measured in the same suite run.
"""
from __future__ import annotations

import json
import math

import numpy as np

from lrobench.performance.paired import common_span, pct, velocity_difference, verdicts
from lrobench.tables import machine, mean_se, write_csv, write_text

# What each measure is, with its unit (for tables and the document).
MEASURES = {
    "v_mean": "time-mean v_COM over [0, T] [m/s]",
    "v_end": "v_COM(T) [m/s]",
    "distance": "COM distance to rest [m]",
    "t_rest": "time to rest [s]",
}
RUN_COLUMNS = ["scene", "stages", "seed", "packing", "h_d", "width_d", "theta", "atoms", "reference", "fidelity",
               "E", "dt_factor_ref", "dt_factor", "pair_style_ref", "pair_style", "measure", "value_ref", "value",
               "diff", "r", "measure2", "value2_ref", "value2", "diff2", "r2", "rel_l2", "flat_distance_ref",
               "flat_distance", "r_flat", "t_end", "cpu_s_ref", "cpu_s", "cpu_ratio", "steps_ref", "steps",
               "max_overlap_d_ref", "max_overlap_d", "settle_fidelity", "settle_cpu_s", "date", "machine", "lammps"]
COLUMNS = ["scene", "stages", "h_d", "width_d", "theta", "reference", "fidelity", "E", "dt_factor_ref", "dt_factor",
           "pair_style_ref", "pair_style", "settle_fidelity", "n_seeds", "seeds", "measure", "value_ref",
           "value_ref_se", "value", "value_se", "diff", "diff_se", "unpaired_se", "r", "r_se", "unpaired_r_se",
           "resolved", "within_tolerance", "resolution_met", "tolerance", "resolution", "measure2", "value2_ref",
           "value2_ref_se", "diff2", "diff2_se", "r2", "r2_se", "rel_l2", "rel_l2_se", "r_flat", "r_flat_se",
           "t_end", "cpu_s_ref", "cpu_s_ref_se", "cpu_s", "cpu_s_se", "cpu_ratio", "cpu_ratio_se", "settle_cpu_s",
           "max_overlap_d_ref", "max_overlap_d", "date", "machine", "lammps"]


def _rel(diff: float, ref: float) -> float:
    """diff / ref, NaN when the reference value is 0 (a layer at rest)."""
    return diff / ref if ref != 0 else math.nan


def rest_measures(run: dict) -> dict:
    """Distance [m] and time [s] from the start of a slope+flat run to rest, and those of its flat stage.

    The flat stage starts at the last sample of stage 1 (the deck records the slope's end).
    Raises ValueError if the run does not end on the flat plane (stage 2).
    """
    com = run["com"]
    t, x, stage = (np.asarray(com[k], float) for k in ("t", "x_com", "stage"))
    if stage.size == 0 or stage[-1] != 2:
        raise ValueError(f"{run.get('scene')}/{run.get('case')} ({run.get('fidelity')}): the COM series does not "
                         "end on the flat plane (stage 2): not a slope+flat run that came to rest")
    on_slope = np.flatnonzero(stage == 1)
    i = int(on_slope[-1]) if on_slope.size else 0
    return {"distance": x[-1] - x[0], "t_rest": t[-1] - t[0], "flat_distance": x[-1] - x[i]}


def pair(ref: dict, run: dict, stages: str) -> dict:
    """The paired measures of one seed: ``run`` (the fidelity) against ``ref`` from the same packing."""
    row = {"measure": None}
    if stages == "slope":
        t_end = common_span([ref, run])
        d, d_ref = velocity_difference(run, ref, t_end), velocity_difference(ref, ref, t_end)
        row.update(measure="v_mean", value_ref=d_ref["v_mean"], value=d["v_mean"], diff=d["dv_mean"],
                   r=d["rel_dv_mean"], measure2="v_end", value2_ref=d_ref["v_end"], value2=d["v_end"],
                   diff2=d["dv_end"], r2=_rel(d["dv_end"], d_ref["v_end"]), rel_l2=d["rel_l2"], t_end=t_end)
    elif stages == "slope+flat":
        m, m_ref = rest_measures(run), rest_measures(ref)
        row.update(measure="distance", value_ref=m_ref["distance"], value=m["distance"],
                   diff=m["distance"] - m_ref["distance"], r=_rel(m["distance"] - m_ref["distance"], m_ref["distance"]),
                   measure2="t_rest", value2_ref=m_ref["t_rest"], value2=m["t_rest"],
                   diff2=m["t_rest"] - m_ref["t_rest"], r2=_rel(m["t_rest"] - m_ref["t_rest"], m_ref["t_rest"]),
                   flat_distance_ref=m_ref["flat_distance"], flat_distance=m["flat_distance"],
                   r_flat=_rel(m["flat_distance"] - m_ref["flat_distance"], m_ref["flat_distance"]),
                   t_end=min(m["t_rest"], m_ref["t_rest"]))
    else:
        raise ValueError(f"stages must be 'slope' or 'slope+flat', got {stages!r}")
    return row


def paired_rows(records: list[dict], reference: str, fidelities: list[str], scenes: dict[str, str]) -> list[dict]:
    """One row per (scene, fidelity, seed): the fidelity's flow against the reference's from the same packing.

    ``scenes`` maps each scene of the study to its ``stages`` ('slope' or 'slope+flat');
    a record may hold several scenes (they shared its packing).
    """
    rows = []
    for rec in records:
        settle = rec["settle"]
        by_scene: dict[str, dict[str, dict]] = {}
        for r in rec["flows"]:
            by_scene.setdefault(r["scene"], {})[r["fidelity"]] = r
        for scene, runs in by_scene.items():
            if scene not in scenes:
                raise ValueError(f"packing {settle['packing']}: scene '{scene}' is not a scene of the study "
                                 f"({sorted(scenes)})")
            missing = sorted({reference, *fidelities} - set(runs))
            if missing:
                raise ValueError(f"packing {settle['packing']}, scene {scene}: no run of {missing}")
            ref = runs[reference]
            rows += [_row(scene, scenes[scene], settle, reference, fidelity, ref, runs[fidelity])
                     for fidelity in fidelities]
    order = list(scenes)
    return sorted(rows, key=lambda r: (order.index(r["scene"]), fidelities.index(r["fidelity"]), r["seed"]))


def _row(scene: str, stages: str, settle: dict, reference: str, fidelity: str, ref: dict, run: dict) -> dict:
    """The row of one seed: ``run`` (at ``fidelity``) against ``ref`` from the packing of ``settle``."""
    return {
        "scene": scene, "stages": stages, "seed": ref["seed"], "packing": ref["packing"],
        **{k: ref[k] for k in ("h_d", "width_d", "theta", "atoms", "E")},
        "reference": reference, "fidelity": fidelity,
        "dt_factor_ref": ref["dt_factor"], "dt_factor": run["dt_factor"],
        "pair_style_ref": ref["pair_style"], "pair_style": run["pair_style"],
        **pair(ref, run, stages),
        "cpu_s_ref": ref["cpu_s"], "cpu_s": run["cpu_s"], "cpu_ratio": ref["cpu_s"] / run["cpu_s"],
        "steps_ref": ref["steps"], "steps": run["steps"],
        "max_overlap_d_ref": ref["max_overlap_d"], "max_overlap_d": run["max_overlap_d"],
        "settle_fidelity": settle["fidelity"], "settle_cpu_s": settle["cpu_s"],
        "date": max(ref["date"], run["date"]), "machine": machine(), "lammps": ref["lammps_version"],
    }


def summary_rows(rows: list[dict], tolerance: float, resolution: float) -> list[dict]:
    """One row per (scene, fidelity): paired means over seeds ± SE, the verdicts, the unpaired SE, CPU."""
    out = []
    for scene, fidelity in dict.fromkeys((r["scene"], r["fidelity"]) for r in rows):
        rs = [r for r in rows if (r["scene"], r["fidelity"]) == (scene, fidelity)]
        s = {k: rs[0][k] for k in ("scene", "stages", "h_d", "width_d", "theta", "reference", "fidelity", "E",
                                   "dt_factor_ref", "dt_factor", "pair_style_ref", "pair_style", "settle_fidelity",
                                   "measure", "measure2", "machine", "lammps")}
        s["n_seeds"] = n = len(rs)
        s["seeds"] = " ".join(str(r["seed"]) for r in rs)
        for key in ("value_ref", "value", "diff", "r", "value2_ref", "diff2", "r2", "rel_l2", "r_flat", "cpu_s_ref",
                    "cpu_s", "cpu_ratio"):
            s[key], s[f"{key}_se"] = mean_se(r.get(key) for r in rs)
        # what as many independent (unpaired) seeds per fidelity would give: sqrt(2) sd_ref / sqrt(n)
        ref_values = np.asarray([r["value_ref"] for r in rs], float)
        s["unpaired_se"] = math.sqrt(2.0) * ref_values.std(ddof=1) / math.sqrt(n) if n > 1 else math.nan
        s["unpaired_r_se"] = _rel(s["unpaired_se"], abs(s["value_ref"]))
        s.update(verdicts(s["r"], s["r_se"], tolerance, resolution))
        s["tolerance"], s["resolution"] = tolerance, resolution
        s["t_end"] = min(r["t_end"] for r in rs)
        s["settle_cpu_s"] = sum(r["settle_cpu_s"] for r in rs)
        s["max_overlap_d_ref"] = max(r["max_overlap_d_ref"] for r in rs)
        s["max_overlap_d"] = max(r["max_overlap_d"] for r in rs)
        s["date"] = max(r["date"] for r in rs)
        out.append(s)
    return out


def _verdict(value) -> str:
    return "n/a (one seed)" if value is None else ("yes" if value else "no")


def _fidelity_text(s: dict, default: str | None) -> str:
    mark = ", the default" if s["fidelity"] == default else ""
    return f"`{s['fidelity']}` (dt_factor {s['dt_factor']:g}, {s['pair_style']}{mark})"


def markdown(summary: list[dict], default: str | None = None) -> str:
    """The summary as a Markdown table (validation.md), with a caption saying what was compared
    (``default``: the fidelity the project's configs use, marked in the caption and the table)."""
    s0 = summary[0]
    fidelities = ", ".join(dict.fromkeys(_fidelity_text(s, default) for s in summary))
    lines = [
        f"{fidelities} (E = {s0['E']:.3g} Pa) against the "
        f"reference `{s0['reference']}` (dt_factor {s0['dt_factor_ref']:g}, {s0['pair_style_ref']}): each seed of a "
        f"scene flows at every fidelity from one packing settled with `{s0['settle_fidelity']}`; r = (fidelity - "
        "reference) / reference of the scene's measure, paired seed by seed, mean over seeds ± standard error; "
        f"machine: {s0['machine']}; LAMMPS {s0['lammps']}; measured up to {max(s['date'] for s in summary)}.",
        "",
        "| scene | stages | h [d] | W [d] | θ [°] | fidelity | dt_factor | seeds | measure | reference | paired r | "
        f"unpaired SE of r | resolved | within {100 * s0['tolerance']:g} % | SE <= {100 * s0['resolution']:g} % | "
        "second measure | paired difference (second) | flat-stage runout r | flow CPU reference [s] | "
        "flow CPU fidelity [s] | less CPU | max overlap [d] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        flat = pct(s["r_flat"], s["r_flat_se"]) if math.isfinite(s["r_flat"]) else ""
        # v_COM(T) of a layer that stopped is ~0: its difference is given in m/s, not relative
        second = (f"Δ = {s['diff2']:+.4f} ± {s['diff2_se']:.4f} m/s" if s["measure2"] == "v_end"
                  else pct(s["r2"], s["r2_se"]))
        lines.append(
            f"| {s['scene']} | {s['stages']} | {s['h_d']:g} | {s['width_d']:g} | {s['theta']:g} | {s['fidelity']}"
            f"{' (default)' if s['fidelity'] == default else ''} | "
            f"{s['dt_factor']:g} | {s['seeds']} | "
            f"{MEASURES[s['measure']]} | {s['value_ref']:.4g} ± {s['value_ref_se']:.2g} | {pct(s['r'], s['r_se'])} | "
            f"{100 * s['unpaired_r_se']:.2f} % | {_verdict(s['resolved'])} | {_verdict(s['within_tolerance'])} | "
            f"{_verdict(s['resolution_met'])} | {MEASURES[s['measure2']]} | {second} | {flat} | "
            f"{s['cpu_s_ref']:.3g} ± {s['cpu_s_ref_se']:.2g} | {s['cpu_s']:.3g} ± {s['cpu_s_se']:.2g} | "
            f"{s['cpu_ratio']:.1f}× | {max(s['max_overlap_d_ref'], s['max_overlap_d']):.4f} |")
    lines += ["", f"Aims: within tolerance = |r| + 2 SE <= {100 * s0['tolerance']:g} %; resolution met = SE <= "
              f"{100 * s0['resolution']:g} %. Resolved = |r| > 2 SE: a difference that is not resolved is smaller "
              "than about 2 SE, not shown to be 0. Unpaired SE = sqrt(2) sd_ref / sqrt(n) relative to the "
              "reference's mean: what as many independent seeds per fidelity would give."]
    return "\n".join(lines) + "\n"


def validation_tables(records, runs_csv, csv, md, reference: str, fidelities: list[str], scenes: dict,
                      tolerance: float, resolution: float, default: str | None = None, log=None) -> None:
    """Snakemake step: validation_runs.csv, validation.csv and validation.md from the group records.

    ``scenes`` maps each scene of the study to its ``stages``; ``fidelities`` are compared with
    ``reference`` on every scene; ``default`` (one of them) is marked in validation.md.
    """
    recs = [json.loads(open(p).read()) for p in records]
    rows = paired_rows(recs, reference, list(fidelities), scenes)
    missing = sorted(set(scenes) - {r["scene"] for r in rows})
    if missing:
        raise ValueError(f"validation: no runs of scenes {missing}")
    write_csv(runs_csv, rows, RUN_COLUMNS)
    summary = summary_rows(rows, tolerance, resolution)
    write_csv(csv, summary, COLUMNS)
    write_text(md, markdown(summary, default))
