#!/usr/bin/env python
"""Cost of a flow run against thickness h and width W, and MPI ranks against parallel jobs.

    .venv/bin/python bench/scaling.py            # runs (cached) + bench/results/scaling.csv + fit
    .venv/bin/python bench/scaling.py --ranks    # also 1 vs 2 ranks vs 2 jobs in parallel (2 processes!)

Proposed default fidelity (E = 1.31e10 Pa, dt_factor 40), 20 deg slope, 4 s of flow.  The
fit: cpu_flow = c_as * atoms * steps, atoms = a_hw * h_d * W_d + a_w * W_d,
steps = duration / dt (the constants go to analysis/dem/stability.py).
"""
from __future__ import annotations

import csv
import json
import subprocess
import sys
import time

import numpy as np

import lro_bench as b

BASE = {"E": 1.31e10, "dt_factor": 40, "duration_s": 4.0, "theta": 20.0, "profiles_every_s": None}
GRID = [(12, 48), (24, 24), (24, 48), (24, 96), (48, 48), (48, 24), (12, 96)]


def run_grid() -> list[dict]:
    rows = []
    for h, w in GRID:
        r = b.run_spec({**BASE, "h_d": h, "width_d": w})
        if not r["ok"]:
            b.log(f"h {h} w {w}: FAILED {r.get('error')[:200]}")
            continue
        f = r["flow"]
        rows.append({"h_d": h, "width_d": w, "atoms": f["atoms"], "steps": f["steps"], "flow_cpu_s": f["cpu_s"],
                     "flow_loop_s": f["loop_s"], "settle_cpu_s": r["settle"]["settle_cpu_s"],
                     "settle_steps": r["settle"]["steps"], "us_per_atom_step": 1e6 * f["cpu_s"] / (f["atoms"] * f["steps"])})
        b.log(f"h {h} w {w}: {rows[-1]}")
    return rows


def fit(rows: list[dict]) -> dict:
    h = np.array([r["h_d"] for r in rows], float)
    w = np.array([r["width_d"] for r in rows], float)
    atoms = np.array([r["atoms"] for r in rows], float)
    A = np.column_stack([h * w, w])
    (a_hw, a_w), *_ = np.linalg.lstsq(A, atoms, rcond=None)
    cost = np.array([r["flow_cpu_s"] for r in rows]) / (atoms * np.array([r["steps"] for r in rows]))
    return {"atoms_per_d2": float(a_hw), "atoms_per_d_width": float(a_w),
            "cpu_s_per_atom_step_median": float(np.median(cost)), "cpu_s_per_atom_step_min": float(cost.min()),
            "cpu_s_per_atom_step_max": float(cost.max())}


def ranks_test() -> list[dict]:
    """1 rank, 2 ranks, and two 1-rank jobs at once, for a 24 d x 96 d layer (cheap fidelity)."""
    out = []
    spec = {**BASE, "h_d": 24, "width_d": 96, "duration_s": 4.0}
    for ranks in (1, 2):
        r = b.run_spec({**spec, "ranks": ranks})
        out.append({"mode": f"1 job x {ranks} rank(s)", "ranks": ranks, "jobs": 1, "flow_cpu_s": r["flow"]["cpu_s"],
                    "flow_wall_s": r["flow"]["wall_s"], "loop_s": r["flow"]["loop_s"]})
    # two independent 1-rank jobs in parallel (seeds 2 and 3, settled beforehand)
    specs = [{**spec, "seed": s} for s in (2, 3)]
    for s in specs:
        b.settle_packing(b.full_spec(s))
    with b.lammps_lock():
        t0 = time.monotonic()
        procs = [subprocess.Popen([sys.executable, "-c",
                                   "import sys, json; sys.path.insert(0, 'bench'); import lro_bench as b; "
                                   f"b.LOCK = b.WORK / 'unused-{s['seed']}.lock'; "
                                   f"r = b.run_spec({s!r}, force=True); print(json.dumps(r['flow']))"],
                                  cwd=b.ROOT, stdout=subprocess.PIPE, text=True) for s in specs]
        flows = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
        wall = time.monotonic() - t0
    out.append({"mode": "2 jobs x 1 rank in parallel", "ranks": 1, "jobs": 2,
                "flow_cpu_s": sum(f["cpu_s"] for f in flows), "flow_wall_s": wall,
                "loop_s": max(f["loop_s"] for f in flows)})
    return out


def main():
    rows = run_grid()
    with open(b.RESULTS / "scaling.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    f = fit(rows)
    print(json.dumps(f, indent=1))
    (b.RESULTS / "scaling_fit.json").write_text(json.dumps(f, indent=1))
    if "--ranks" in sys.argv:
        rr = ranks_test()
        with open(b.RESULTS / "ranks.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rr[0]))
            w.writeheader()
            w.writerows(rr)
        for r in rr:
            print(r)


if __name__ == "__main__":
    main()
