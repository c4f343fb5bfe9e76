"""The default run end to end: what `make run` does, timed (wall, LAMMPS, overheads, savings).

Runs ``snakemake -j<cores>`` of a project config in a fresh folder and writes
``default_run.json``:

  wall_s            wall time of the whole snakemake run
  lammps_loop_s     sum of LAMMPS "Loop time" over every run (from the run records)
  postprocess_s     sum of the com_series/depth_profiles/dump_profiles rule times
  overhead          wall_s / (lammps_loop_s / cores) - 1
  postprocess_frac  postprocess_s / lammps_loop_s
  fraction_of_bound steps run / the stage's upper bound, by slope_stop (min, max)
  savings           CPU seconds not spent thanks to early stops and shared packings,
                    priced at each run's own measured cost per step
"""
from __future__ import annotations

import csv as csvlib
import json as jsonlib
import shutil
import subprocess
import sys
import time
from pathlib import Path

from analysis.dem.decks import steps, time_step
from analysis.scenes import cases_from_config, load_config

from lrobench.tables import lammps_version, machine, now_utc, write_json

ROOT = Path(__file__).resolve().parents[3]


def _bench_seconds(path: Path) -> float:
    with open(path) as fh:
        return float(next(csvlib.DictReader(fh, delimiter="\t"))["s"])


def _repo_path(path: Path) -> str:
    """``path`` relative to the repository when inside it (tracked records hold no machine paths)."""
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return path.name


def default_run_json(configfile, cost_model, stability_map, json, cores: int, log) -> None:
    """Snakemake step: run the project workflow on ``configfile`` in a fresh folder and summarise it.

    ``cost_model`` and ``stability_map`` are inputs only so that the suite makes them
    first: the project reads the tracked copies in bench/results/ at import.
    """
    work = Path(json).parent.parent / "raw" / Path(json).stem
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    timed_run(configfile, work, json, cores, log)


def timed_run(configfile, work, json, cores: int, log, extra_args=()) -> None:
    """Run ``snakemake -j<cores>`` of ``configfile`` in ``work`` (results kept) and write ``json``.

    Also the body of ``make paper`` (``python -m lrobench.performance.default_run``), which runs
    in the repository itself so that ``make status`` follows it and an interrupted run resumes.
    """
    work = Path(work)
    snakemake = Path(sys.executable).with_name("snakemake")
    config_path = Path(configfile).resolve()
    t0 = time.monotonic()
    with open(log, "w") as stream:
        subprocess.run([str(snakemake), "-s", str(ROOT / "Snakefile"), "--directory", str(work), "--configfile",
                        str(config_path), f"-j{cores}", "-q", *extra_args], check=True, stdout=stream,
                       stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    runs = {p: jsonlib.loads(p.read_text()) for p in work.glob("results/*/*/lammps/run.json")}
    layers = [jsonlib.loads(p.read_text()) for p in work.glob("results/packings/*/*/layer.json")]
    loop = sum(r["loop_s"] for r in runs.values()) + sum(r["loop_s"] for r in layers)
    post = sum(_bench_seconds(p) for name in ("com_series", "depth_profiles", "dump_profiles")
               for p in work.glob(f"benchmarks/**/{name}.tsv"))
    cases = {(c.scene, c.name): c for c in cases_from_config(load_config(config_path))}
    early, fractions = 0.0, {}
    for path, run in runs.items():
        case = cases[(path.parts[-4], path.parts[-3])]
        dt = time_step(case.material, case.numerics)
        bound = steps(case.duration_s, dt) + (steps(case.flat_max_s, dt) if case.has_flat else 0)
        early += max(0, bound - run["steps"]) * run["loop_s"] / run["steps"]
        # what analysis.dem.cost.EXPECTED_FRACTION guesses, measured
        fractions.setdefault(case.slope_stop, []).append(run["steps"] / bound)
    settle_mean = sum(r["loop_s"] for r in layers) / max(1, len(layers))
    write_json(json, {
        "date": now_utc(), "machine": machine(), "lammps": lammps_version(), "config": _repo_path(config_path),
        "note": "wall_s covers only the jobs this invocation ran (results already present are not redone)",
        "cores": cores, "cases": len(runs), "packings": len(layers), "wall_s": wall, "lammps_loop_s": loop,
        "postprocess_s": post, "overhead": wall / (loop / cores) - 1, "postprocess_frac": post / loop,
        "fraction_of_bound": {stop: [min(f), max(f)] for stop, f in fractions.items()},
        "savings": {"early_stops_s": early, "shared_packings_s": (len(runs) - len(layers)) * settle_mean,
                    "note": "CPU seconds not spent: steps not run below each stage's upper bound, and settles "
                            "not repeated per case; priced at each run's own measured cost per step"},
    })


def invocation_history(directory, since: str) -> list[dict]:
    """Snakemake invocations in ``directory`` since ``since`` (ISO time), from its own logs.

    Each ``.snakemake/log/<start>.snakemake.log`` gives the start (its name) and the end (the
    file's last write); dry runs and lock-only calls (logs under 100 bytes) are left out.
    A set that was stopped and resumed is the sum of its invocations.
    """
    import datetime as dt
    import os

    t0 = dt.datetime.fromisoformat(since).replace(tzinfo=dt.timezone.utc)
    out = []
    for log in sorted(Path(directory, ".snakemake", "log").glob("*.snakemake.log")):
        start = dt.datetime.strptime(log.name.split(".")[0], "%Y-%m-%dT%H%M%S").replace(tzinfo=dt.timezone.utc)
        if start < t0 or log.stat().st_size < 100:
            continue
        end = dt.datetime.fromtimestamp(os.path.getmtime(log), dt.timezone.utc)
        text = log.read_text(errors="replace")
        state = ("failed" if "job execution failed" in text else
                 "complete" if "Elapsed time" in text else "stopped")
        out.append({"start": start.isoformat(), "end": end.isoformat(timespec="seconds"),
                    "wall_s": (end - start).total_seconds(), "ended": state, "log": log.name})
    return out


def add_history(json_path, directory, since: str) -> dict:
    """Amend ``json_path`` (written by :func:`timed_run`) with every invocation of the set since ``since``."""
    record = jsonlib.loads(Path(json_path).read_text())
    runs = invocation_history(directory, since)
    record["invocations"] = runs
    record["wall_s_all_invocations"] = sum(r["wall_s"] for r in runs)
    record["overhead_all_invocations"] = record["wall_s_all_invocations"] / (record["lammps_loop_s"] / record["cores"]) - 1
    record["note"] = ("wall_s covers only the last invocation; lammps_loop_s covers every run of the set; "
                      "wall_s_all_invocations sums the invocations listed (a set stopped and resumed, "
                      "runs resuming from their checkpoints)")
    write_json(json_path, record)
    return record


def main(argv=None) -> int:
    """``make paper``: the paper-scale config in the repository, timed into bench/results/paper_run.json."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--configfile", default=str(ROOT / "config" / "paper.yaml"))
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "paper_run.json"))
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--log", default=str(ROOT / "logs" / "paper_run.log"))
    ap.add_argument("--directory", default=str(ROOT), help="working directory of the run (default: the repository)")
    ap.add_argument("--keep-going", action="store_true",
                    help="go on with independent jobs when one fails (the run still fails at the end)")
    ap.add_argument("--history-since", metavar="ISO_TIME",
                    help="do not run: add every snakemake invocation of --directory since this UTC time to --json")
    args = ap.parse_args(argv)
    if args.history_since:
        rec = add_history(args.json, args.directory, args.history_since)
        print(f"{len(rec['invocations'])} invocations, {rec['wall_s_all_invocations']:.0f} s of wall time in all")
        return 0
    Path(args.log).parent.mkdir(parents=True, exist_ok=True)
    print(f"running {args.configfile} with -j{args.cores}; snakemake output in {args.log}; "
          f"follow it with `make status CONFIG={args.configfile}`", flush=True)
    timed_run(args.configfile, args.directory, args.json, args.cores, args.log,
              extra_args=("--keep-going",) if args.keep_going else ())
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
