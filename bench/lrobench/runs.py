"""LAMMPS runs of the suite, through the project's own run path (:mod:`analysis.dem.simulate`).

Each function runs in its own Python process (a snakemake ``script:`` job), so
``getrusage(RUSAGE_CHILDREN)`` around a call counts exactly the CPU seconds
(user + sys) of the LAMMPS processes it started.  CPU time, unlike wall time,
is hardly disturbed by other jobs sharing the cores.
"""
from __future__ import annotations

import hashlib
import json
import resource
import shutil
import time
from pathlib import Path

from analysis.dem import simulate
from analysis.dem.decks import time_step
from analysis.dem.lammps_output import read_ave_time
from analysis.scenes import Case

from lrobench.tables import now_utc, write_json


def child_cpu_s() -> float:
    """User + sys CPU seconds of every finished child process of this process."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


class Measured:
    """Context manager: CPU seconds of the children and wall seconds of the block."""

    def __enter__(self):
        self.cpu0, self.wall0 = child_cpu_s(), time.monotonic()
        return self

    def __exit__(self, *exc):
        self.cpu_s = child_cpu_s() - self.cpu0
        self.wall_s = time.monotonic() - self.wall0
        return False


def numerics_record(case: Case) -> dict:
    """The numerical setting of a case, flat (for records and CSV rows)."""
    num = case.numerics
    return {"fidelity": case.fidelity, "E": num["E"], "dt_factor": num["dt_factor"],
            "dt_s": time_step(case.material, num), "pair_style": num["pair_style"], "skin_d": num["skin_d"],
            "h_d": case.h_d, "width_d": case.width_d, "seed": case.seed}


def settle_packing(case: Case, folder, log=None) -> dict:
    """Loose packing -> settled restart of ``case``'s packing in ``folder``; returns its record.

    Writes ``initial.data``, ``in.settle.lmp``, ``settled.restart``, ``settled.dump``,
    ``layer.json`` (the project's) and ``settle.json`` (this record) into ``folder``.
    Raises :class:`analysis.dem.launch.LammpsRunError` if settling fails.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    info = simulate.write_initial_packing(case, folder / "initial.data", folder / "in.settle.lmp")
    with Measured() as m:
        layer = simulate.settle(case, folder / "in.settle.lmp", folder / "initial.data", folder / "settled.restart",
                                folder / "settled.dump", folder / "layer.json", log=log)
    record = {**numerics_record(case), "packing": case.packing, "stage": "settle", "date": now_utc(),
              "atoms": info["n_flow"] + info["n_base"], "n_flow": info["n_flow"], "steps": layer["steps"],
              "sim_s": layer["steps"] * time_step(case.material, case.numerics), "loop_s": layer["loop_s"],
              "cpu_s": m.cpu_s, "wall_s": m.wall_s, "max_overlap_d": layer["max_overlap_d"],
              "h_d_measured": layer["h_d_measured"], "lammps_version": layer["lammps_version"],
              "ranks": layer["ranks"]}
    write_json(folder / "settle.json", record)
    return record


# A finished flow keeps its record here, inside its raw folder, so that a study extended by
# another fidelity reruns only the new flows (run_group).
FLOW_RECORD = "flow.json"


def file_sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def deck_path(out_dir) -> Path:
    """The flow deck of the raw folder ``out_dir`` (beside it: LAMMPS runs inside the folder)."""
    out_dir = Path(out_dir)
    return out_dir.parent / f"{out_dir.name}.in.flow.lmp"


def finished_flow(case: Case, packing_dir, out_dir, packing_sha256: str | None = None) -> dict | None:
    """The record of a finished flow of ``case`` in ``out_dir``, or None.

    Reused only if the deck rendered now is byte-identical to the one that ran and the packing
    it started from is the same file (SHA-256 of ``settled.restart``, ``packing_sha256`` if the
    caller has it): same inputs, same run.
    """
    packing_dir, out_dir = Path(packing_dir), Path(out_dir)
    record, deck = out_dir / FLOW_RECORD, deck_path(out_dir)
    if not (record.is_file() and deck.is_file()):
        return None
    rec = json.loads(record.read_text())
    fresh = deck.with_name(deck.name + ".check")
    try:
        simulate.render_flow(case, packing_dir / "layer.json", fresh)
        same_deck = fresh.read_bytes() == deck.read_bytes()
    finally:
        fresh.unlink(missing_ok=True)
    if packing_sha256 is None:
        packing_sha256 = file_sha256(packing_dir / "settled.restart")
    if not same_deck or rec.get("packing_sha256") != packing_sha256:
        return None
    return rec


def run_flow(case: Case, packing_dir, out_dir, ranks: int = 1, log=None, packing_sha256: str | None = None) -> dict:
    """Render and run the flow deck of ``case`` from the settled packing in ``packing_dir``.

    The raw LAMMPS folder goes to ``out_dir`` (the project's ``run_flow``); returns the
    run's record with its COM series (t [s], x_com [m], v_com [m/s], ke [J/kg], stage),
    also written to ``out_dir/flow.json`` with ``packing_sha256`` (hashed here if not given).
    """
    packing_dir, out_dir = Path(packing_dir), Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    deck = deck_path(out_dir)
    simulate.render_flow(case, packing_dir / "layer.json", deck)
    with Measured() as m:
        summary = simulate.run_flow(case, deck, packing_dir / "settled.restart", out_dir, ranks=ranks, log=log)
    com = read_ave_time(out_dir / "com.txt")
    record = {**numerics_record(case), "case": case.name, "scene": case.scene, "theta": case.theta,
              "packing": case.packing, "stage": "flow", "date": now_utc(), "atoms": summary["atoms"],
              "steps": summary["steps"], "sim_s": summary["steps"] * time_step(case.material, case.numerics),
              "loop_s": summary["loop_s"], "cpu_s": m.cpu_s, "wall_s": m.wall_s,
              "max_overlap_d": summary["max_overlap_d"], "lammps_version": summary["lammps_version"],
              "ranks": summary["ranks"], "raw": str(out_dir),
              "packing_sha256": packing_sha256 or file_sha256(packing_dir / "settled.restart"),
              "com": {k: com[k].tolist() for k in ("t", "x_com", "v_com", "ke", "stage")}}
    write_json(out_dir / FLOW_RECORD, record)
    return record


def settle(case: Case, restart, record, log) -> None:
    """Snakemake step: settle ``case``'s packing into the folder of ``restart`` (record: settle.json)."""
    if Path(record).parent != Path(restart).parent or Path(record).name != "settle.json":
        raise ValueError(f"{record}: the settle record must be settle.json next to {restart}")
    with open(log, "w") as stream:
        settle_packing(case, Path(restart).parent, log=stream)


def run_group(group, packing, record, log) -> None:
    """Snakemake step: every flow of a :class:`lrobench.suite.FlowGroup`, one after the other.

    ``packing`` is the group's ``settled.restart``; ``record`` receives the settle
    record and one record per flow (a failed run fails the step, naming the case).
    A flow finished earlier from the same deck and packing is reused (:func:`finished_flow`):
    adding a fidelity to a study runs only the new flows.  Its CPU is that of its own run.
    """
    packing_dir = Path(packing).parent
    settled = json.loads((packing_dir / "settle.json").read_text())
    packing_sha = file_sha256(packing)  # one packing for every flow of the group
    runs = []
    with open(log, "w") as stream:
        for case in group.flows:
            out = Path(group.run_dir(case))
            done = finished_flow(case, packing_dir, out, packing_sha)
            if done is not None:
                print(f"{case.scene}/{case.fidelity}/{case.name}: finished earlier from the same deck and "
                      f"packing, reused ({out})", file=stream, flush=True)
                runs.append(done)
                continue
            if out.exists():  # left by an interrupted earlier attempt, or from other inputs
                shutil.rmtree(out)
            runs.append(run_flow(case, packing_dir, out, log=stream, packing_sha256=packing_sha))
    write_json(record, {"study": group.study, "settle": settled, "flows": runs})
