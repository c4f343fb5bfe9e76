"""MPI ranks against parallel jobs: one case with 1 rank, with 2 ranks, and two 1-rank runs at once.

All three start from the same settled packing.  This study runs two LAMMPS
processes at the same time (both cores): run it on an otherwise idle machine.
"""
from __future__ import annotations

import shutil
import threading
from pathlib import Path

from lrobench.runs import Measured, run_flow
from lrobench.tables import machine, now_utc, write_csv


def ranks_csv(case, packing, csv, log) -> None:
    """Snakemake step: CPU and wall time of the three modes, and cases per wall-second."""
    packing_dir = Path(packing).parent
    work = Path(csv).parent.parent / "raw" / "ranks"
    if work.exists():
        shutil.rmtree(work)
    rows = []
    with open(log, "w") as stream:
        for ranks in (1, 2):
            r = run_flow(case, packing_dir, work / f"ranks{ranks}", ranks=ranks, log=stream)
            rows.append({"mode": f"1 job x {ranks} rank(s)", "ranks": ranks, "jobs": 1, "cpu_s": r["cpu_s"],
                         "wall_s": r["wall_s"], "loop_s": r["loop_s"], "cases_per_wall_s": 1 / r["wall_s"]})
        results = {}

        def one(i):
            results[i] = run_flow(case, packing_dir, work / f"parallel{i}", ranks=1)

        threads = [threading.Thread(target=one, args=(i,)) for i in (1, 2)]
        with Measured() as m:
            for t in threads:
                t.start()
            for t in threads:
                t.join()
        if set(results) != {1, 2}:
            raise RuntimeError("ranks: one of the two parallel runs failed (see the log)")
        rows.append({"mode": "2 jobs x 1 rank at once", "ranks": 1, "jobs": 2, "cpu_s": m.cpu_s,
                     "wall_s": m.wall_s, "loop_s": max(r["loop_s"] for r in results.values()),
                     "cases_per_wall_s": 2 / m.wall_s})
    stamp = {"case": f"{case.scene}/{case.name}", "fidelity": case.fidelity, "atoms": r["atoms"],
             "date": now_utc(), "machine": machine(), "lammps": r["lammps_version"]}
    write_csv(csv, [{**row, **stamp} for row in rows])
