#!/usr/bin/env python
"""Run time against error: run every setting of the trade-off benchmark (cached).

    .venv/bin/python bench/run_tradeoff.py [group ...]
    # groups: ref knobs combos extra runout_scatter io width ranks2 (default: all, in that order)

Reference = paper fidelity (E = 1.31e10 Pa, dt_factor 1, granular pair style,
skin 0.3 d) for a 24 d thick, 48 d wide layer on a 20 deg slope, 8 s of flow,
seeds 1-3, plus one runout case (H_COM = 1 m, seed 1).  Each other setting
changes one knob or several.  Records land in bench/results/runs/ (one JSON per
run); bench/tradeoff_table.py turns them into pareto.csv / pareto.png.
Runs one LAMMPS process at a time.
"""
from __future__ import annotations

import sys

import lro_bench as b

SEEDS = (1, 2, 3)
REF = {"E": 1.31e10, "dt_factor": 1.0}


def settings() -> dict[str, dict]:
    """name -> spec overrides of the accel case (each run for SEEDS)."""
    s = {"reference": dict(REF)}
    # one knob at a time (from the reference) ...
    s["dt5"] = {**REF, "dt_factor": 5}
    # ... and combined (cheap side)
    for E in (1.31e10, 3.3e9, 1.31e9, 6.5e8):
        for dt in (10, 20, 40):
            s[f"E{E:.3g}_dt{dt}"] = {"E": E, "dt_factor": dt}
    for dt in (60, 80, 120):
        s[f"E1.31e+10_dt{dt}"] = {"E": 1.31e10, "dt_factor": dt}
    s["E1.31e+10_dt40_hh"] = {"E": 1.31e10, "dt_factor": 40, "pair_style": "gran/hertz/history"}
    s["E1.31e+10_dt40_w96"] = {"E": 1.31e10, "dt_factor": 40, "width_d": 96}
    s["E1.31e+10_dt40_2ranks"] = {"E": 1.31e10, "dt_factor": 40, "ranks": 2}
    for E in (3.3e9, 1.31e9):
        s[f"E{E:.3g}_dt20_hh"] = {"E": E, "dt_factor": 20, "pair_style": "gran/hertz/history"}
        s[f"E{E:.3g}_dt20_hh_skin0.1"] = {"E": E, "dt_factor": 20, "pair_style": "gran/hertz/history", "skin_d": 0.1}
        s[f"E{E:.3g}_dt20_hh_skin0.5"] = {"E": E, "dt_factor": 20, "pair_style": "gran/hertz/history", "skin_d": 0.5}
    s["E1.31e9_dt20_w24"] = {"E": 1.31e9, "dt_factor": 20, "width_d": 24}
    s["E1.31e9_dt20_w96"] = {"E": 1.31e9, "dt_factor": 20, "width_d": 96}
    s["E1.31e9_dt20_hh_w24"] = {"E": 1.31e9, "dt_factor": 20, "width_d": 24, "pair_style": "gran/hertz/history"}
    s["E1.31e9_dt20_com0.01"] = {"E": 1.31e9, "dt_factor": 20, "com_every_s": 0.01, "profiles_every_s": 0.1}
    s["E1.31e9_dt20_dumps"] = {"E": 1.31e9, "dt_factor": 20, "dumps_every_s": 0.1, "profiles_every_s": 0.1}
    return s


GROUPS = {
    "ref": ["reference"],
    "knobs": ["dt5"],
    "combos": [n for n in settings() if n.startswith("E") and "_dt" in n and "_w" not in n
               and "com0" not in n and "dumps" not in n],
    "io": ["E1.31e9_dt20_com0.01", "E1.31e9_dt20_dumps"],
    "extra": ["E1.31e+10_dt60", "E1.31e+10_dt80", "E1.31e+10_dt120", "E1.31e+10_dt40_hh"],
    "ranks2": ["E1.31e+10_dt40_2ranks"],
    "width": ["E1.31e+10_dt40_w96", "E1.31e9_dt20_w24", "E1.31e9_dt20_w96", "E1.31e9_dt20_hh_w24"],
}


def runout_spec(overrides: dict) -> dict:
    return {**overrides, "kind": "runout", "H_com": 1.0, "seed": 1, "profiles_every_s": None, "duration_s": 20.0}


def runout_seeds(name: str, seeds=SEEDS) -> None:
    """Runout of several seeds: the seed scatter of L_COM (single-seed runout errors are noisy)."""
    spec = settings()[name]
    for seed in seeds:
        r = b.run_spec({**runout_spec(spec), "seed": seed})
        _report(name + " runout", seed, r)


def run_setting(name: str, seeds=SEEDS, runout=True) -> None:
    spec = settings()[name]
    for seed in seeds:
        r = b.run_spec({**spec, "seed": seed})
        _report(name, seed, r)
        if runout and seed == 1:
            r = b.run_spec(runout_spec(spec))
            _report(name + " runout", seed, r)


def _report(name, seed, r):
    if r["ok"]:
        b.log(f"{name} seed {seed}: cpu {b.total_cpu(r):.1f} s (flow {r['flow']['cpu_s']:.1f}), "
              f"v_end {r['com']['v_com'][-1]:.3f}, overlap {r['flow']['max_overlap_d']:.4f} d")
    else:
        b.log(f"{name} seed {seed}: FAILED {r.get('error', '')[:300]}")


def main(argv):
    groups = argv or ["all"]
    if groups == ["all"]:
        groups = ["ref", "knobs", "combos", "extra", "runout_scatter", "io", "width", "ranks2"]
    done = set()
    if "runout_scatter" in groups:
        groups.remove("runout_scatter")
        runout_seeds("E1.31e+10_dt40")
    for g in groups:
        names = GROUPS.get(g, [g])
        for name in names:
            if name in done:
                continue
            done.add(name)
            run_setting(name, runout=g in ("ref", "knobs", "combos", "extra"))


if __name__ == "__main__":
    main(sys.argv[1:])
