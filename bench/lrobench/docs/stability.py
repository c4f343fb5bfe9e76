"""Sections 3 and 4 of docs/performance.md: numerical stability (the measured map and the overlap fit)
and the verification summaries (restitution, pair styles), from their summary files.
"""
from __future__ import annotations

import json
import math

from lrobench.docs.common import date_range, overlap_cell, summary_file
from lrobench.tables import num, read_csv


def stability_section(files: dict, spec: dict) -> list[str]:
    runs = read_csv(summary_file(files, "stability", "stability.csv"))
    smap = json.loads(summary_file(files, "stability", "stability_map.json").read_text())
    ov = smap["overlap"]
    out = [
        "## 3. Numerical stability (`bench/results/stability.csv`, `stability_boundary.csv`, "
        "`stability_map.json`, `stability.png`)", "",
        "Each run settles its own packing at the cell's numerics, flows down the slope until the COM dropped "
        "`H_com`, then on the flat plane until at rest (the `stability` scene of bench/config/suite.yaml, the "
        "project's `in.flow.lmp`). Criteria: lost atoms; NaN; the layer not at rest within the settle window "
        "while its kinetic energy no longer decays (still decaying = inconclusive); kinetic energy growing on "
        f"the flat plane; largest overlap above {smap['scan']['overlap_limit_d']:g} d (reported, and modelled "
        "separately).", "",
        f"Re-measured runs ({date_range(runs)}):", "",
        "| E [Pa] | h [d] | dt_factor | load ρ_p g h / E | verdict | largest overlap [d] | CPU [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        out.append(f"| {num(r['E']):.3g} | {num(r['h_d']):g} | {num(r['dt_factor']):g} | {num(r['pi_load']):.2g} | "
                   f"{r['verdict']} | {overlap_cell(r['max_overlap_d'])} | {num(r['cpu_s']):.1f} |")
    out += [
        "", "The map `analysis.dem.stability` uses (`stability_map.json`, copied into the package as "
        "`analysis/dem/data/stability_map.json`; it lists every cell's evidence with "
        "its source). A time step counts as stable only if no scan saw it or a smaller one fail, and it lies below "
        "every factor of the re-scan that was still settling at the end of the window:", "",
        "| E [Pa] | h [d] | load | largest stable dt_factor (from) | smallest unstable (from) | what failed there | "
        "still settling at | earlier scan: stable / unstable |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def end(value, source):
        return "" if value is None else f"{value:g} ({(source or '').split()[0]})"

    for c in smap["cells"]:
        old = [e for e in c["evidence"] if e["source"] == "earlier"]
        stable = sorted({e["dt_factor"] for e in old if e["outcome"] == "stable"})
        unstable = sorted({e["dt_factor"] for e in old if e["outcome"] == "unstable"})
        prev = (", ".join(f"{v:g}" for v in stable) + " / " + ", ".join(f"{v:g}" for v in unstable)) if old else ""
        undecided = ", ".join(f"{v:g}" for v in c.get("inconclusive_dt_factors", []))
        out.append(f"| {c['E']:.3g} | {c['h_d']:g} | {c['pi_load']:.2g} | "
                   f"{end(c['largest_stable_dt_factor'], c['largest_stable_source'])} | "
                   f"{end(c['smallest_unstable_dt_factor'], c['smallest_unstable_source'])} | {c['criterion'] or ''} | "
                   f"{undecided} | {prev} |")
    only_old = [c for c in smap["cells"] if c["source"] == "earlier"]
    mixed = [c for c in smap["cells"] if c["source"] == "re-measured and earlier"]
    out += ["", f"{len(smap['cells']) - len(only_old)} of {len(smap['cells'])} cells were re-measured; "
            f"{len(mixed)} of them take one end from the earlier scan, {len(only_old)} cells are the earlier "
            f"measurements alone. Earlier scan: {smap['scan'].get('earlier_source') or 'none'}.", ""]
    out += [
        f"Largest grain overlap of a run at a stable time step, fitted to {ov['n_runs']} runs (load "
        f"{ov['pi_range'][0]:.2g}-{ov['pi_range'][1]:.2g}): {ov['a_typical']:.3g} (Π/Π_ref)^{ov['exponent']:.3f} d "
        f"(least squares: about half the runs above), envelope {ov['a_envelope']:.3g} (Π/Π_ref)^{ov['exponent']:.3f} d "
        f"(every run below), Π_ref = {ov['pi_ref']:.3g} (a 24 d layer at E = 1.31e10 Pa). "
        "`analysis.dem.stability.check_numerics` refuses a fidelity whose typical largest overlap exceeds its "
        "`max_overlap_d`, or whose dt_factor exceeds the boundary (log-log interpolation in the load of the "
        "largest stable factors, never extrapolated upwards).", "",
    ]
    return out


def verification_section(files: dict) -> list[str]:
    out = ["## 4. Verification summaries (`bench/results/restitution.csv`, `pair_style_collisions.csv`, "
           "`pair_style_layer.csv`)", ""]
    p = summary_file(files, "restitution", "restitution.csv")
    if p:
        rows = read_csv(p)
        dev = max(abs(num(r["e_viscoelastic"]) - num(r["e_ode"])) for r in rows)
        const = [num(r["e_coeff_restitution"]) for r in rows]
        out.append(f"* Restitution of two disks ({len(rows)} impacts, {date_range(rows)}): LAMMPS viscoelastic vs the "
                   f"SciPy integration of the same force law, largest |Δe| = {dev:.1e}; `coeff_restitution` "
                   f"gives e = {min(const):.4f}-{max(const):.4f} for the set value.")
    p = summary_file(files, "pair_style", "pair_style_collisions.csv")
    if p:
        rows = read_csv(p)
        head = [r for r in rows if num(r["v_t"]) == 0]
        obl = [r for r in rows if num(r["v_t"]) > 0]
        out.append(f"* `gran/hertz/history` vs `granular`, two-disk collisions ({date_range(rows)}): head-on largest "
                   f"|Δe| = {max((num(r['abs_de']) for r in head), default=math.nan):.1e}; oblique largest relative "
                   "difference of the tangential velocity after the hit "
                   f"{max((abs(num(r['vt_after_granular']) / num(r['vt_after_hertz_history']) - 1) for r in obl), default=math.nan):.1%}.")
    p = summary_file(files, "pair_style", "pair_style_layer.csv")
    if p:
        rows = read_csv(p)
        last = max(rows, key=lambda r: num(r["t_s"]))
        cpu_g, cpu_k = num(last["cpu_s_granular"]), num(last["cpu_s_hertz_history"])
        out.append(f"* The same settled layer ({last['atoms']} grains, dt_factor {num(last['dt_factor']):g}) run "
                   f"{num(last['t_s']):.3g} s with either style: largest grain displacement between the two "
                   f"{num(last['max_dx_d']):.1e} d; flow CPU {cpu_g:.2f} s (`granular`) vs {cpu_k:.2f} s "
                   f"(`gran/hertz/history`), ratio {cpu_g / cpu_k:.2f} in this one run.")
    return out + [""]
