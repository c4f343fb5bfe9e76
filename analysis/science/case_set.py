"""What a configured case set will cost before it runs: the loop time of every flow run, predicted.

    python -m analysis.science.case_set config/paper.yaml [overlay.yaml ...] \\
        [--measured bench/results/paper_cost_check.csv] [--csv docs/paper/case_set_cost.csv] \
        [--scenes-csv docs/paper/case_set_scenes.csv] [--json docs/paper/case_set_cost.json]

Per case, the simulated time the run will last (``simulated_s``, ``source``):

* ``duration`` stop: the scene's ``duration_s``;
* ``steady`` stop: the measured simulated time of the same (scene, case) in ``--measured`` (the
  last paper-scale run's cost check), else the scene's bound ``duration_s`` (an upper bound);
* ``distance`` stop: the paper's law (``analysis.science.compare_runout.solver_runout`` with the model
  rheology ``case.steady_rheology``) from rest to the foot (t_s) plus the flat-plane solver to rest.

and the cost model's CPU seconds for that simulated time (``analysis.dem.cost.run_cpu_seconds``,
``predicted_s``).  Where ``--measured`` holds the same (scene, case), its measured loop time is
``measured_s``; ``R`` = sum(measured) / sum(predicted) over those cases of the same stop kind
corrects the model for the rest (``expected_s`` = measured where known, else predicted x R of the
kind; R = 1 for a kind with no measured case).  The settled packings are not in the sum (a
packing is shared by every case of its fidelity, thickness, width and seed, and settles in a
small fraction of the flow time).  LAMMPS's loop time is wall time of one core: on a shared
machine it includes the load.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

FIELDS = ("scene", "case", "h_d", "theta", "H_com", "slope_stop", "simulated_s", "source", "predicted_s",
          "measured_s", "expected_s")


def simulated_seconds(case, measured: dict | None = None) -> tuple[float, str]:
    """(simulated time [s], where it comes from) of the flow run of ``case`` (module docstring)."""
    import theory
    from analysis.science.compare_runout import solver_runout

    if case.slope_stop == "duration":
        return float(case.duration_s), "duration_s"
    if case.slope_stop == "steady":
        m = (measured or {}).get((case.scene, case.name))
        if m is not None and math.isfinite(m["simulated_s"]):
            return m["simulated_s"], "measured"
        return float(case.duration_s), "bound duration_s"
    d, g = case.material["d"], case.material["g"]
    rh = theory.Rheology(**case.steady_rheology)
    try:
        r = solver_runout(case.H_com, case.h_d * d, d, case.theta, rh, g)
    except ValueError:
        return float(case.duration_s + (case.flat_max_s if case.has_flat else 0.0)), "bound (no theory)"
    flat = min(float(r["t_stop"]), case.flat_max_s) if case.has_flat else 0.0
    return float(r["t_s"]) + flat, "paper's law (solver)"


def read_measured(path) -> dict:
    """{(scene, case): {simulated_s, loop_s}} of a cost-check CSV (``bench/results/paper_cost_check.csv``)."""
    out = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            out[(r["scene"], r["case"])] = {"simulated_s": float(r["simulated_s"]), "loop_s": float(r["loop_s"])}
    return out


def predict(cases, measured: dict | None = None) -> tuple[list[dict], dict]:
    """One row per case (``FIELDS``) and a summary {n_cases, predicted_s, measured_s, expected_s, R per kind}."""
    from analysis.dem.cost import run_cpu_seconds

    measured = measured or {}
    rows = []
    for c in cases:
        sim, src = simulated_seconds(c, measured)
        m = measured.get((c.scene, c.name))
        rows.append({"scene": c.scene, "case": c.name, "h_d": c.h_d, "theta": c.theta,
                     "H_com": c.H_com if c.H_com is not None else float("nan"), "slope_stop": c.slope_stop,
                     "simulated_s": sim, "source": src, "predicted_s": run_cpu_seconds(c, sim),
                     "measured_s": m["loop_s"] if m is not None else float("nan")})
    ratio = {}
    for kind in sorted({r["slope_stop"] for r in rows}):
        known = [r for r in rows if r["slope_stop"] == kind and math.isfinite(r["measured_s"])]
        p = sum(r["predicted_s"] for r in known)
        ratio[kind] = sum(r["measured_s"] for r in known) / p if known and p > 0 else 1.0
    for r in rows:
        r["expected_s"] = r["measured_s"] if math.isfinite(r["measured_s"]) else r["predicted_s"] * ratio[r["slope_stop"]]
    new = [r for r in rows if not math.isfinite(r["measured_s"])]
    summary = {"n_cases": len(rows), "n_measured": len(rows) - len(new),
               "predicted_s": sum(r["predicted_s"] for r in rows),
               "expected_s": sum(r["expected_s"] for r in rows),
               "measured_s": sum(r["measured_s"] for r in rows if math.isfinite(r["measured_s"])),
               "new_expected_s": sum(r["expected_s"] for r in new), "R": ratio}
    return rows, summary


def main(argv=None) -> int:
    from analysis.scenes import cases_from_config, load_config
    from analysis.science.tables import write_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="+")
    ap.add_argument("--measured", default=None, help="a cost-check CSV (scene, case, simulated_s, loop_s)")
    ap.add_argument("--csv", default=None, help="write the per-case rows here")
    ap.add_argument("--scenes-csv", default=None, help="write one row per scene here")
    ap.add_argument("--json", default=None, help="write the summary (totals, R) here")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    cases = cases_from_config(load_config(*a.configs))
    rows, s = predict(cases, read_measured(a.measured) if a.measured else None)
    if a.csv:
        Path(a.csv).parent.mkdir(parents=True, exist_ok=True)
        write_table(rows, csv_path=a.csv, columns=FIELDS)
    by = {}
    for r in rows:
        by.setdefault(r["scene"], []).append(r)
    scenes = [{"scene": k, "cases": len(rs), "measured_before": sum(math.isfinite(r["measured_s"]) for r in rs),
               "expected_s": sum(r["expected_s"] for r in rs)} for k, rs in by.items()]
    if a.scenes_csv:
        write_table(scenes, csv_path=a.scenes_csv, floatfmt="{:.0f}")
    if a.json:
        import json

        Path(a.json).write_text(json.dumps({**s, "expected_h": s["expected_s"] / 3600.0,
                                            "command": "python -m analysis.science.case_set " + " ".join(
                                                sys.argv[1:] if argv is None else argv)}, indent=2) + "\n")
    for scene, rs in by.items():
        print(f"{scene:14s} {len(rs):3d} cases  expected {sum(r['expected_s'] for r in rs):8.0f} s loop")
    print(f"total: {s['n_cases']} cases ({s['n_measured']} measured before), expected loop time "
          f"{s['expected_s']:.0f} s = {s['expected_s'] / 3600:.2f} h of one core (new cases {s['new_expected_s']:.0f} s; "
          f"model/measured correction R = " + ", ".join(f"{k} {v:.3g}" for k, v in s["R"].items()) + ")")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
