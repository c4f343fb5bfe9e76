"""Sections 1 and 1b of docs/performance.md: run time against error (the Pareto study) and the
validation of the default fidelity where it is hardest, from their summary files.
"""
from __future__ import annotations

import math

import numpy as np

from lrobench.docs.common import is_true, pct, summary_file
from lrobench.tables import num, read_csv


def pareto_section(files: dict, spec: dict) -> list[str]:
    runs = read_csv(summary_file(files, "pareto", "pareto_runs.csv"))
    summ = read_csv(summary_file(files, "pareto", "pareto.csv"))
    md = summary_file(files, "pareto", "pareto.md").read_text()
    ref = next(s for s in summ if is_true(s["is_reference"]))
    default = next(s for s in summ if is_true(s["is_default"]))
    r0 = runs[0]
    is_paper = num(ref["E"]) == 1.31e10 and num(ref["dt_factor"]) == 1 and ref["pair_style"] == "granular"
    paper = ": the paper's numerics" if is_paper else ""
    ref_runs = [r for r in runs if r["fidelity"] == ref["fidelity"]]
    v_end = [num(r["v_end"]) for r in ref_runs]
    seed_sd = float(np.std(v_end, ddof=1)) if len(v_end) > 1 else math.nan
    out = [
        "## 1. Run time against error (`bench/results/pareto.csv`, `pareto_runs.csv`, `pareto.md`, `pareto.png`)",
        "",
        f"Case: h = {num(r0['h_d']):g} d, width {num(r0['width_d']):g} d, {num(r0['theta']):g}° slope, "
        f"{num(ref['duration_s']):.3g} s of flow from rest, seeds {', '.join(sorted({r['seed'] for r in runs}))}. "
        f"Reference: fidelity `{ref['fidelity']}` (E = {num(ref['E']):.3g} Pa, dt_factor {num(ref['dt_factor']):g}, "
        f"`{ref['pair_style']}`{paper}). Every other fidelity flows from the reference's settled "
        "packing of the same seed. Difference measure: the paired relative difference of the time-mean "
        "v_COM over the run, mean over seeds ± standard error; also v_COM at the end of the run. "
        "CPU = the flow stage only (the packing is shared); `less CPU` = mean over seeds of "
        "reference CPU / fidelity CPU, same packing, same suite run.",
        "",
        md.strip().split("\n", 2)[2],  # the table of pareto.md, without its caption
        "",
    ]
    n = len(v_end)
    unpaired = math.sqrt(2.0) * seed_sd / math.sqrt(n)
    paired = num(next(s for s in summ if is_true(s["is_default"]))["dv_end_se"])
    helps = ("pairing halves the noise or better" if paired < 0.5 * unpaired else
             "pairing reduces the noise" if paired < unpaired else
             "pairing does not reduce the noise at this time: the runs of one seed have decorrelated")
    out += [
        f"* Seed-to-seed spread of the reference: v_COM(T) = {np.mean(v_end):.3f} m/s, standard deviation "
        f"{seed_sd:.3f} m/s over {n} seeds. Two independent sets of {n} seeds would give a standard error of "
        f"{unpaired:.3f} m/s on the difference of their means; the paired standard error of Δv_COM(T) of the "
        f"default is {paired:.3f} m/s: {helps}.",
    ]
    resolved = [s["fidelity"] for s in summ if is_true(s["resolved"])]
    out.append("* Differences resolved at 2 SE: " + (", ".join(f"`{f}`" for f in resolved) if resolved else
               "none; at this length of run the study resolves differences of about 2 SE = "
               + ", ".join(f"{200 * num(s['rel_dv_mean_se']):.0f} %" for s in summ if not is_true(s["is_reference"]))
               + " (in the order of the table)") + ".")
    m, se = num(default["rel_dv_mean"]), num(default["rel_dv_mean_se"])
    tol = num(default["tolerance"])
    verdict = ("within the tolerance" if is_true(default["within_tolerance"]) else
               "**not shown to be within the tolerance**")
    resolved = ("a resolved difference (|mean| > 2 SE)" if is_true(default["resolved"])
                else "no resolved difference (|mean| <= 2 SE)")
    out += [
        f"* The project's default fidelity (`{default['fidelity']}`: E = {num(default['E']):.3g} Pa, "
        f"dt_factor {num(default['dt_factor']):g}, `{default['pair_style']}`: the setting of config/config.yaml's "
        "fidelity `fast`, checked by tests/test_bench_fits.py) "
        f"costs {num(default['cpu_ratio']):.1f}× ± {num(default['cpu_ratio_se']):.1f} less flow CPU than the "
        f"reference; its paired time-mean v_COM difference is {pct(m, se)}: {resolved}, {verdict} of "
        f"{100 * tol:g} % (|mean| + 2 SE = {100 * (abs(m) + 2 * se):.2f} %); largest overlap "
        f"{num(default['max_overlap_d']):.4f} d.",
    ]
    for s in summ:
        if is_true(s["is_reference"]) or is_true(s["is_default"]):
            continue
        out.append(f"* `{s['fidelity']}` (dt_factor {num(s['dt_factor']):g}, `{s['pair_style']}`): "
                   f"{num(s['cpu_ratio']):.1f}× less CPU, paired difference "
                   f"{pct(num(s['rel_dv_mean']), num(s['rel_dv_mean_se']))}.")
    return out + [""]


# The primary measures of the validation study (lrobench.performance.validation.MEASURES, in words).


MEASURE = {"v_mean": "time-mean v_COM over the run", "distance": "COM distance travelled until at rest"}


def verdicts(s: dict) -> str:
    """What a validation row says of its paired difference, in words (never "0" for a small one)."""
    m, se, tol, res = num(s["r"]), num(s["r_se"]), num(s["tolerance"]), num(s["resolution"])
    if not math.isfinite(se):
        return f"paired r = {100 * m:+.2f} % from one seed: not assessed (no standard error)"
    resolved = (f"resolved (|r| > 2 SE = {200 * se:.2f} %)" if is_true(s["resolved"]) else
                f"not resolved: smaller than about 2 SE = {200 * se:.2f} %, the smallest difference these seeds "
                "resolve")
    within = (f"the {100 * tol:g} % aim is met (|r| + 2 SE = {100 * (abs(m) + 2 * se):.2f} %)"
              if is_true(s["within_tolerance"]) else
              f"the {100 * tol:g} % aim is **not met** (|r| + 2 SE = {100 * (abs(m) + 2 * se):.2f} %)")
    resolution = (f"the {100 * res:g} % resolution aim is met (SE = {100 * se:.2f} %)" if is_true(s["resolution_met"])
                  else f"the {100 * res:g} % resolution aim is **not met** (SE = {100 * se:.2f} %: more seeds or "
                  "longer runs)")
    return f"paired r = {pct(m, se)}: {resolved}; {within}; {resolution}"


def validation_section(files: dict) -> list[str]:
    summ = read_csv(summary_file(files, "validation", "validation.csv"))
    md = summary_file(files, "validation", "validation.md").read_text()
    s0 = summ[0]
    fids = list(dict.fromkeys((s["fidelity"], num(s["dt_factor"]), s["pair_style"]) for s in summ))
    scenes = list(dict.fromkeys(s["scene"] for s in summ))
    named = ", ".join(f"`{f}` (dt_factor {dt:g}, `{ps}`)" for f, dt, ps in fids)
    out = [
        "## Validation of the default fidelity where it is hardest (`bench/results/validation.csv`, "
        "`validation_runs.csv`, `validation.md`)", "",
        ("Section 1 compares fidelities on one scene. " if "pareto" in files else "") +
        f"Here {named} (E = {num(s0['E']):.3g} Pa) "
        f"{'are' if len(fids) > 1 else 'is'} compared with the "
        f"reference `{s0['reference']}` (dt_factor {num(s0['dt_factor_ref']):g}, `{s0['pair_style_ref']}`) on "
        f"{len(scenes)} scenes chosen where the default is least likely to hold"
        + (": on each scene the fidelities make a time-step front" if len(fids) > 1 else "") +
        ". Each seed of a scene flows at every "
        f"fidelity from one packing settled with `{s0['settle_fidelity']}`, so r = (fidelity - reference) / "
        "reference of the scene's measure is paired seed by seed (mean over seeds ± standard error). Measure: "
        "on a slope, the time-mean v_COM over the run" + (" (as in section 1)" if "pareto" in files else "") +
        "; with a flat plane, the COM distance travelled until at rest. Aims: |r| + 2 SE within "
        f"{100 * num(s0['tolerance']):g} %, and SE at most {100 * num(s0['resolution']):g} %.",
        "",
        md.strip().split("\n", 2)[2],  # the table of validation.md, without its caption
        "",
    ]
    for s in summ:
        ref, ref_se = num(s["value_ref"]), num(s["value_ref_se"])
        unit = "m/s" if s["measure"].startswith("v_") else ("m" if s["measure"] == "distance" else "s")
        stop = ("slope then flat plane" if s["stages"] == "slope+flat" else
                f"slope, T = {num(s['t_end']):.3g} s")
        line = (f"* `{s['scene']}` at `{s['fidelity']}` (h = {num(s['h_d']):g} d, W = {num(s['width_d']):g} d, "
                f"{num(s['theta']):g}°, {stop}, seeds {s['seeds']}): reference {MEASURE[s['measure']]} "
                f"{ref:.4g} ± {ref_se:.2g} {unit}; {verdicts(s)}. As many independent seeds per fidelity would "
                f"give SE = {100 * num(s['unpaired_r_se']):.2f} %.")
        m2, se2 = num(s["r2"]), num(s["r2_se"])
        if s["measure2"] == "v_end":
            line += (f" v_COM at the end of the run: paired Δ = {num(s['diff2']):+.4f} ± "
                     f"{num(s['diff2_se']):.4f} m/s.")
        else:
            line += (f" Time to rest: paired r = {pct(m2, se2)}; distance run on the "
                     f"flat plane alone: paired r = {pct(num(s['r_flat']), num(s['r_flat_se']))}.")
        line += (f" Flow CPU {num(s['cpu_s_ref']):.3g} s against {num(s['cpu_s']):.3g} s "
                 f"({num(s['cpu_ratio']):.1f}× less); largest overlap "
                 f"{max(num(s['max_overlap_d_ref']), num(s['max_overlap_d'])):.4f} d.")
        out.append(line)
    return out + [""]
