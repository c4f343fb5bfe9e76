"""What a finite slide will cost, before running it: the project's cost model on the slide's atoms.

    cpu = per_atom_step(dt, pair_style) * atoms * (fill + slide) / dt + overhead_s   [s, one core]

``per_atom_step`` and ``overhead_s`` are the measured cost model's (:mod:`analysis.dem.cost`,
a slowly flowing layer); ``atoms`` is exact (the case's geometry, :func:`slope_packing`);
the fill lasts about max(``fill_min_s + FILL_EXTRA_S``, ``FILL_TAU sqrt(h/g)``) and the slide
about ``SLIDE_TAU sqrt(H/g)`` of simulated time.  SLIDE_TAU and FILL_TAU are upper envelopes of
the slides run so far (``docs/slide/cases.csv``: stop_time / sqrt(H/g), fill_time / sqrt(h/g)),
to be refitted when the sweep grows.  The measured CPU per atom-step of the slides grows with
their size beyond the model's (a slowly flowing layer): ``docs/slide/fits.json`` holds the
measured / predicted ratio per slope height.  Run as a command it prints the predicted cost of every case of a config
(and, with ``--json``, writes it):

    .venv/bin/python -m analysis.dem.slide_cost config/slide_full.yaml --json docs/slide/full_sweep_cost.json
"""
from __future__ import annotations

import math
import sys

from analysis.dem import cost
from analysis.dem.contact import time_step
from analysis.dem.slide import fill_min_s, slope_packing
from analysis.scenes import SlideCase, load_config, slide_cases_from_config

SLIDE_TAU = 21.0  # slide duration / sqrt(H/g), upper envelope of the measured runs (20.96)
FILL_TAU = 9.5  # fill duration / sqrt(h/g), h the layer thickness, upper envelope of the measured runs (9.46)
FILL_EXTRA_S = 1.0  # and at least fill_min_s + FILL_EXTRA_S [s]


def predicted_seconds(case: SlideCase) -> tuple[int, float]:
    """(atoms, simulated seconds of fill + slide) of ``case``."""
    slope = slope_packing(case)
    g = case.material["g"]
    slide_s = min(case.slide_max_s, max(case.rest_min_s, SLIDE_TAU * math.sqrt(case.H / g)))
    fill_s = max(fill_min_s(slope, g) + FILL_EXTRA_S, FILL_TAU * math.sqrt(case.h_layer_d * case.material["d"] / g))
    return slope.n_atoms, fill_s + slide_s


def predicted_cpu_seconds(case: SlideCase) -> dict:
    """Predicted atoms, simulated seconds, steps and CPU seconds (one core) of ``case``."""
    num, mat = case.numerics, case.material
    dt = time_step(num["dt_factor"], num["E"], mat["d"], mat["rho_p"])
    atoms, seconds = predicted_seconds(case)
    steps = math.ceil(seconds / dt)
    per = (cost.CPU_PER_ATOM_STEP + cost.CPU_PER_ATOM_STEP_PER_DT * dt) * cost.PAIR_STYLE_COST[num["pair_style"]]
    return {"scene": case.scene, "case": case.name, "atoms": atoms, "grains": slope_packing(case).n_flow,
            "simulated_s": seconds, "steps": steps, "cpu_s": per * atoms * steps + cost.CPU_OVERHEAD_S}


def sweep_cost(*config_paths) -> list[dict]:
    """:func:`predicted_cpu_seconds` of every slide case of the merged configs."""
    return [predicted_cpu_seconds(c) for c in slide_cases_from_config(load_config(*config_paths))]


def write_json(rows: list[dict], path, configs) -> None:
    """The predicted sweep as JSON (atomic): the model's constants, every case, the totals."""
    import json
    import os
    from pathlib import Path

    payload = {"configs": [str(c) for c in configs], "slide_tau": SLIDE_TAU, "fill_tau": FILL_TAU,
               "fill_extra_s": FILL_EXTRA_S,
               "cases": len(rows), "cpu_s_total": sum(r["cpu_s"] for r in rows),
               "cpu_min_total": sum(r["cpu_s"] for r in rows) / 60.0,
               "cpu_s_max": max(r["cpu_s"] for r in rows), "grains_max": max(r["grains"] for r in rows), "rows": rows}
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(payload, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    out = None
    if "--json" in argv:
        i = argv.index("--json")
        if i + 1 >= len(argv):
            print("--json needs a path", file=sys.stderr)
            return 2
        out = argv[i + 1]
        del argv[i:i + 2]
    if not argv:
        print("usage: python -m analysis.dem.slide_cost CONFIG.yaml [OVERLAY.yaml ...] [--json OUT.json]",
              file=sys.stderr)
        return 2
    rows = sweep_cost(*argv)
    if out is not None:
        write_json(rows, out, argv)
    print(f"{'scene':<10} {'case':<16} {'grains':>7} {'atoms':>7} {'sim s':>7} {'CPU s':>8}")
    for r in rows:
        print(f"{r['scene']:<10} {r['case']:<16} {r['grains']:>7} {r['atoms']:>7} {r['simulated_s']:>7.1f} "
              f"{r['cpu_s']:>8.1f}")
    total = sum(r["cpu_s"] for r in rows)
    print(f"{len(rows)} cases, predicted {total:.0f} CPU s = {total / 60:.1f} CPU min (one core each)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
