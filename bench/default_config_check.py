#!/usr/bin/env python
"""Summarise a snakemake run of a config: LAMMPS loop time vs predict_cpu_seconds, overlaps.

The benchmark tsv's cpu_time (snakemake samples the process tree) under-reads
long LAMMPS runs (it stays near 15 s for runs of 25-33 s of loop time), so the
comparison uses LAMMPS's own loop time (wall of the run loop; the machine was
lightly loaded), which is an upper bound of the CPU time.

    cd /tmp/bench_default && /work/main/.venv/bin/snakemake -s /work/main/Snakefile \
        --configfile /work/main/config/bench_default.yaml -j1
    .venv/bin/python bench/default_config_check.py /tmp/bench_default config/bench_default.yaml
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import lro_bench as b
from analysis.dem import stability as st
from analysis.dem.decks import time_step
from analysis.scenes import cases_from_config, load_config


def tsv(path: Path) -> dict:
    rows = list(csv.DictReader(open(path), delimiter="\t"))
    return rows[0]


def main(work: str, config_path: str) -> None:
    work = Path(work)
    config = load_config(config_path)
    out = []
    for case in cases_from_config(config):
        run = json.loads((work / "results" / case.scene / case.name / "lammps" / "run.json").read_text())
        bench = tsv(work / "benchmarks" / case.scene / case.name / "run_flow.tsv")
        simulated = run["steps"] * time_step(case.material, case.numerics)
        n = case.numerics
        pred = st.predict_cpu_seconds(case.h_d, case.width_d, simulated, n["E"], n["dt_factor"])
        out.append({"scene": case.scene, "case": case.name, "simulated_s": round(simulated, 2), "atoms": run["atoms"],
                    "steps": run["steps"], "cpu_s": float(bench["cpu_time"]), "wall_s": float(bench["s"]),
                    "loop_s": run["loop_s"], "predicted_cpu_s": round(pred, 1),
                    "loop_over_predicted": round(run["loop_s"] / pred, 2), "max_overlap_d": round(run["max_overlap_d"], 4)})
    settle = sum(float(tsv(p)["cpu_time"]) for p in (work / "benchmarks" / "packings").rglob("settle.tsv"))
    with open(b.RESULTS / "default_config_run.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(out[0]))
        w.writeheader()
        w.writerows(out)
    for r in out:
        print(r)
    print(f"flow loop total {sum(r['loop_s'] for r in out):.1f} s, settling (tsv cpu) {settle:.1f} s, "
          f"predicted flow {sum(r['predicted_cpu_s'] for r in out):.1f} s")


if __name__ == "__main__":
    main(*sys.argv[1:3])
