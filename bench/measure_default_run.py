"""Measure the default run end to end: wall time, LAMMPS time, overheads, savings.

    .venv/bin/python bench/measure_default_run.py [--workdir DIR] [--keep]

Runs `snakemake -j2` on config/config.yaml in a fresh folder (what `make run`
does), then writes bench/results/default_run.json:
  wall_s            wall time of the whole snakemake run
  lammps_loop_s     sum of LAMMPS "Loop time" over every run (from the logs)
  lammps_rule_s     sum of the settle/run_flow rule times (snakemake benchmark files)
  postprocess_s     sum of the com_series/depth_profiles/dump_profiles rule times
  overhead          wall_s / (lammps_loop_s / cores) - 1   (aim: <= 10 %)
  postprocess_frac  postprocess_s / lammps_loop_s            (aim: <= 5 %)
  savings           what the shared packings and the early stops saved, estimated
                    from the measured cost per step of each run
"""
from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.dem.decks import steps, time_step  # noqa: E402
from analysis.scenes import cases_from_config, load_config  # noqa: E402


def _cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def _bench_seconds(path: Path) -> float:
    with open(path) as fh:
        row = next(csv.DictReader(fh, delimiter="\t"))
    return float(row["s"])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "default_run.json")
    args = ap.parse_args(argv)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="longrunout-default-"))
    snakemake = Path(sys.executable).with_name("snakemake")
    t0 = time.monotonic()
    subprocess.run([str(snakemake), "-s", str(ROOT / "Snakefile"), "--directory", str(work),
                    f"-j{args.cores}", "-q"], check=True)
    wall = time.monotonic() - t0

    runs = [json.loads(p.read_text()) for p in work.glob("results/*/*/lammps/run.json")]
    layers = [json.loads(p.read_text()) for p in work.glob("results/packings/*/*/layer.json")]
    loop = sum(r["loop_s"] for r in runs) + sum(r["loop_s"] for r in layers)
    lammps_rules = sum(_bench_seconds(p) for name in ("settle", "run_flow")
                       for p in work.glob(f"benchmarks/**/{name}.tsv"))
    post = sum(_bench_seconds(p) for name in ("com_series", "depth_profiles", "dump_profiles")
               for p in work.glob(f"benchmarks/**/{name}.tsv"))

    # Savings, from each run's own measured cost per step.
    config = load_config(ROOT / "config" / "config.yaml")
    cases = {(c.scene, c.name): c for c in cases_from_config(config)}
    early = 0.0
    for path in work.glob("results/*/*/lammps/run.json"):
        scene, name = path.parts[-4], path.parts[-3]
        case, run = cases[(scene, name)], json.loads(path.read_text())
        per_step = run["loop_s"] / run["steps"]
        dt_case = time_step(case.material, case.numerics)
        bound = steps(case.duration_s, dt_case) + (steps(case.flat_max_s, dt_case) if case.has_flat else 0)
        early += max(0, bound - run["steps"]) * per_step
    settle_mean = sum(r["loop_s"] for r in layers) / max(1, len(layers))
    shared = (len(runs) - len(layers)) * settle_mean
    result = {
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cores": os.cpu_count(), "cpu": _cpu_model(), "python": platform.python_version()},
        "cores": args.cores,
        "cases": len(runs),
        "packings": len(layers),
        "wall_s": round(wall, 1),
        "lammps_loop_s": round(loop, 1),
        "lammps_rule_s": round(lammps_rules, 1),
        "postprocess_s": round(post, 1),
        "overhead": round(wall / (loop / args.cores) - 1, 3),
        "postprocess_frac": round(post / loop, 4),
        "savings": {
            "early_stops_s": round(early, 1),
            "shared_packings_s": round(shared, 1),
            "note": "CPU seconds not spent: steps not run below each stage's upper bound (steady "
                    "state / at rest / slope length reached), and settles not repeated per case; "
                    "priced at each run's own measured cost per step",
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    if not args.keep and args.workdir is None:
        shutil.rmtree(work, ignore_errors=True)
    return result


if __name__ == "__main__":
    main()
