#!/usr/bin/env python
"""30 s check of the proposed default against dt_factor 10 (indistinguishable from the
paper's fidelity over the 8 s reference runs, err_vcom 2.1 %), 3 seeds each.

    .venv/bin/python bench/long_check.py      # -> bench/results/long_check.csv
"""
from __future__ import annotations

import csv

import numpy as np

import lro_bench as b

SETTINGS = {
    "E1.31e+10_dt10_30s": {"E": 1.31e10, "dt_factor": 10},
    "E1.31e+10_dt40_30s": {"E": 1.31e10, "dt_factor": 40},
    "E1.31e+10_dt40_hh_30s": {"E": 1.31e10, "dt_factor": 40, "pair_style": "gran/hertz/history"},
    "E1.31e+09_dt20_30s": {"E": 1.31e9, "dt_factor": 20},
}
T = 30.0


def main():
    grid = np.arange(0.1, T + 1e-9, 0.1)
    curves, cpu, ov = {}, {}, {}
    for name, spec in SETTINGS.items():
        recs = [b.run_spec({**spec, "duration_s": T, "profiles_every_s": None, "seed": s}) for s in (1, 2, 3)]
        for r in recs:
            b.log(f"{name}: ok {r['ok']} cpu {b.total_cpu(r) if r['ok'] else float('nan'):.1f} "
                  f"v_end {r['com']['v_com'][-1] if r['ok'] else float('nan'):.3f}")
        recs = [r for r in recs if r["ok"]]
        curves[name] = np.array([b.vcom_on_grid(r, grid) for r in recs])
        cpu[name] = float(np.mean([b.total_cpu(r) for r in recs]))
        ov[name] = max(r["flow"]["max_overlap_d"] for r in recs)
    ref = curves["E1.31e+10_dt10_30s"].mean(axis=0)
    rows = []
    for name, c in curves.items():
        m = c.mean(axis=0)
        rows.append({"setting": name, "cpu_s": round(cpu[name], 1),
                     "err_vcom_vs_dt10": round(float(np.linalg.norm(m - ref) / np.linalg.norm(ref)), 4),
                     "seed_scatter": round(float(np.linalg.norm(c.std(axis=0, ddof=1)) / np.linalg.norm(m)), 4),
                     "v_com_30s_mean": round(float(m[-1]), 3), "v_com_30s_std": round(float(c[:, -1].std(ddof=1)), 3),
                     "max_overlap_d": round(ov[name], 4)})
    with open(b.RESULTS / "long_check.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
