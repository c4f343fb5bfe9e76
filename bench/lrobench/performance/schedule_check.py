"""The job order and MPI ranks of a case set, judged by replaying the scheduler (issue 20.5).

For the cases of a config (``make paper``: config/paper.yaml) this replays Snakemake's choice
(:func:`analysis.dem.schedule.list_schedule`: at every free core the ready job of highest
priority; every packing first, as workflow/rules/packing.smk's priority 1000000 asks; a flow
after its packing) on 2 cores, for

* ``measured``: the LAMMPS loop time of every flow run of the last ``make paper``
  (``paper_cost_check.csv``) and its packings (the rest of ``paper_run.json``'s lammps_loop_s,
  shared out in proportion to the cost model's settle prediction);
* ``predicted``: the cost model's CPU for each case's expected run
  (:func:`analysis.dem.schedule.expected_cpu_seconds`) at the config's current numerics, and its
  settle prediction for each packing: what the next ``make paper`` should take;

each with the orders and ranks listed in :data:`ORDERS`.  Snakemake's own overhead and the
post-processing jobs (35 s of the last set) are not in it.

    python -m lrobench.performance.schedule_check CONFIG --check paper_cost_check.csv \
        --run paper_run.json --csv schedule.csv --md schedule.md
"""
from __future__ import annotations

from pathlib import Path

from analysis.dem.schedule import Job, expected_cpu_seconds, list_schedule, lower_bound, makespan

from lrobench.tables import machine, now_utc, num, read_csv, write_csv, write_text

PACKING_PRIORITY = 1_000_000  # workflow/rules/packing.smk
COLUMNS = ["times", "cases", "packings", "order", "ranks", "makespan_s", "makespan_min", "lower_bound_s", "over_bound",
           "cpu_s", "last_job", "last_start_s", "date", "machine"]


def _old_priority(case) -> float:
    """flow.smk's priority before issue 20.5: a guessed fraction of the upper-bound CPU."""
    from analysis.dem.cost import cpu_seconds

    return {"duration": 1.0, "steady": 0.4, "distance": 0.2}[case.slope_stop] * cpu_seconds(case, "flow")


def _is_fig3_96(case) -> bool:
    return case.scene == "acceleration" and case.h_d >= 96


# name -> (priority of a flow job from (case, its CPU), ranks of a case)
ORDERS = {
    "fig3_96d_last": (lambda c, cpu: -1.0 if _is_fig3_96(c) else _old_priority(c), lambda c: 1),
    "old_priority": (lambda c, cpu: _old_priority(c), lambda c: 1),
    "expected_cpu": (lambda c, cpu: expected_cpu_seconds(c), lambda c: 1),
    "expected_cpu_96d_2ranks": (lambda c, cpu: expected_cpu_seconds(c), lambda c: 2 if _is_fig3_96(c) else 1),
    "longest_first_known": (lambda c, cpu: cpu, lambda c: 1),
}
ORDER_TEXT = {
    "fig3_96d_last": "the three 96 d Figure 3 runs after every other run (the order of the last make paper, "
                     "whose wall time its measured row reproduces)",
    "old_priority": "flow.smk's old priority (0.4 / 0.2 x the upper-bound CPU of a steady / distance stop)",
    "expected_cpu": "priority = expected CPU (analysis.dem.schedule.case_priority: flow.smk's priority)",
    "expected_cpu_96d_2ranks": "the same, the three 96 d Figure 3 runs on 2 MPI ranks",
    "longest_first_known": "longest first by the run times themselves (what a perfect cost model would give)",
}


def jobs_for(cases, flow_cpu: dict, settle_cpu: dict, order: str) -> list[Job]:
    """Packing and flow jobs of ``cases``; ``flow_cpu[(scene, case)]``, ``settle_cpu[packing key]`` [s]."""
    prio, ranks = ORDERS[order]
    jobs = [Job(f"settle {key}", cpu, PACKING_PRIORITY) for key, cpu in settle_cpu.items()]
    for c in cases:
        cpu = flow_cpu[(c.scene, c.name)]
        jobs.append(Job(f"{c.scene}/{c.name}", cpu, prio(c, cpu), ranks(c), after=(f"settle {_packing(c)}",)))
    return jobs


def _packing(case) -> str:
    return f"{case.fidelity}/{case.packing}"


def _settle_predictions(cases) -> dict:
    from analysis.dem.cost import predict_settle_cpu_seconds

    out = {}
    for c in cases:
        num_, mat = c.numerics, c.material
        out.setdefault(_packing(c), predict_settle_cpu_seconds(
            c.h_d, c.width_d, num_["E"], num_["dt_factor"], d=mat["d"], rho_p=mat["rho_p"],
            pair_style=num_.get("pair_style", "granular")))
    return out


def schedule_rows(configs, check_csv, run_json, cores: int = 2) -> list[dict]:
    """One row per (times, order): the replayed makespan against its lower bound."""
    import json

    from analysis.dem.cost import MPI_EFFICIENCY
    from analysis.scenes import cases_from_config, load_config

    cases = cases_from_config(load_config(*configs))
    measured = {(r["scene"], r["case"]): num(r["loop_s"]) for r in read_csv(check_csv)}
    by_key = {(c.scene, c.name): c for c in cases}
    unknown = sorted(k for k in measured if k not in by_key)
    if unknown:
        raise ValueError(f"{check_csv}: runs {unknown[:3]} ({len(unknown)}) are no case of {configs}")
    ran = [by_key[k] for k in measured]  # the set that ran (the config may have grown since)
    settle_ran = _settle_predictions(ran)
    settle_total = json.loads(Path(run_json).read_text())["lammps_loop_s"] - sum(measured.values())
    scale = settle_total / sum(settle_ran.values())
    times = {
        "measured": (ran, measured, {k: v * scale for k, v in settle_ran.items()}),
        "predicted": (cases, {(c.scene, c.name): expected_cpu_seconds(c) for c in cases}, _settle_predictions(cases)),
    }
    eff = MPI_EFFICIENCY if MPI_EFFICIENCY is not None else 1.0
    rows = []
    for label, (subset, flow_cpu, settle_cpu) in times.items():
        for order in ORDERS:
            jobs = jobs_for(subset, flow_cpu, settle_cpu, order)
            slots = list_schedule(jobs, cores, mpi_efficiency=eff)
            span, bound = makespan(slots), lower_bound(jobs, cores)
            last = max(slots, key=lambda s: s.end_s)
            rows.append({"times": label, "cases": len(subset), "packings": len(settle_cpu), "order": order,
                         "ranks": "2 for the 96 d Figure 3 runs" if "2ranks" in order else "1",
                         "makespan_s": span, "makespan_min": span / 60, "lower_bound_s": bound,
                         "over_bound": span / bound - 1, "cpu_s": sum(j.cpu_s for j in jobs),
                         "last_job": last.name, "last_start_s": last.start_s, "date": now_utc(),
                         "machine": machine()})
    return rows


def markdown(rows: list[dict], cores: int = 2) -> str:
    lines = [f"Replayed schedules of the set on {cores} cores (`lrobench/performance/schedule_check.py`): "
             "makespan against the lower bound max(CPU / cores, longest job).  `measured`: the run times of "
             "the last make paper (paper_cost_check.csv, paper_run.json); `predicted`: the cost model's "
             "expected CPU per case at the config's current numerics.", "",
             "| times | cases (packings) | order | ranks | makespan [min] | lower bound [min] | over the bound | CPU [s] | last job (start [min]) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['times']} | {r['cases']} ({r['packings']}) | {r['order']} | {r['ranks']} | {r['makespan_min']:.1f} | "
                     f"{r['lower_bound_s'] / 60:.1f} | {100 * r['over_bound']:+.1f} % | {r['cpu_s']:.0f} | "
                     f"{r['last_job']} ({r['last_start_s'] / 60:.1f}) |")
    lines += ["", "Orders:", ""] + [f"* `{k}`: {v}" for k, v in ORDER_TEXT.items()]
    return "\n".join(lines) + "\n"


def schedule_study(config, check, run, csv, md, cost_model=None, log=None) -> None:
    """Snakemake step: schedule.csv and schedule.md for the set of ``config`` (make paper's one
    config file; ``cost_model`` is an input only so that a refit comes first)."""
    rows = schedule_rows([config], check, run)
    write_csv(csv, rows, COLUMNS)
    write_text(md, markdown(rows))


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", help="the set's config file (make paper: config/paper.yaml)")
    ap.add_argument("--check", required=True, help="paper_cost_check.csv")
    ap.add_argument("--run", required=True, help="paper_run.json")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    args = ap.parse_args(argv)
    schedule_study(args.config, args.check, args.run, args.csv, args.md)
    print(Path(args.md).read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
