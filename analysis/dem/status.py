"""Which LAMMPS runs of the configured workflow are done, running or waiting.

    python -m analysis.dem.status [results_dir] [--configfile config/config.yaml]
    make status

A run is *done* when its output exists (``results/<scene>/<case>/lammps/``, or
``results/packings/<fidelity>/<packing>/settled.restart``), *running* while its
scratch folder (``.lammps.run-*/``, ``.settled.restart.run-*/``, see
:func:`analysis.dem.launch.run_deck`) holds a ``log.lammps``, and *waiting*
otherwise.  For a running run the simulated time of the last thermo line of its
log is set against its target, the sum of the deck's ``run`` commands times its
``timestep`` (an upper bound: a run stops earlier when its stop condition is met,
distance, steady state or rest), and the wall time left is estimated from the
rate of simulated time per wall second over the log's recent thermo lines.  The
wall time of a thermo line is recovered from LAMMPS's ``cpuremain`` column
(``CPULeft`` = elapsed x steps left / steps done in the current ``run``); without
two such lines ``cpuremain`` itself is the estimate.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from analysis.scenes import Case, cases_from_config, load_config, packings_from_cases

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = ROOT / "config" / "config.yaml"
RECENT_LINES = 5  # thermo lines over which the rate is measured
STALE_S = 600.0  # a log silent for longer than this (and 10 thermo intervals) may belong to a dead run


@dataclass
class Progress:
    """Where a running LAMMPS run stands, from its deck and its log."""

    time_s: float | None  # simulated time of the last thermo line
    target_s: float | None  # upper bound of the simulated time (all `run` commands)
    rate: float | None  # simulated seconds per wall second over the recent lines
    left_s: float | None  # estimated wall seconds left (upper bound)
    silent_s: float  # wall seconds since the log last changed


@dataclass
class RunStatus:
    kind: str  # "settle" or "flow"
    label: str  # "packings/<fidelity>/<packing>" or "<scene>/<case>"
    state: str  # "done", "running" or "waiting"
    folder: Path | None = None  # the scratch folder of a running run
    progress: Progress | None = None


def deck_plan(deck_text: str) -> tuple[float | None, list[tuple[int, bool]]]:
    """``timestep`` [s] of a rendered deck and its ``run`` commands as (N, upto)."""
    dt, runs = None, []
    for line in deck_text.splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) >= 2 and words[0] == "timestep":
            dt = float(words[1])
        elif len(words) >= 2 and words[0] == "run":
            runs.append((int(float(words[1])), "upto" in words[2:]))
    return dt, runs


def thermo_sections(log_text: str) -> list[dict]:
    """Thermo output of a LAMMPS log: one section per ``run``, {"columns": [...], "rows": [[...], ...]}."""
    sections: list[dict] = []
    current = None
    for line in log_text.splitlines():
        words = line.split()
        if words and words[0] == "Step":
            current = {"columns": words, "rows": []}
            sections.append(current)
            continue
        if current is None or not words:
            continue
        if len(words) != len(current["columns"]):
            current = None if line.startswith("Loop time") else current
            continue
        try:
            current["rows"].append([float(w) for w in words])
        except ValueError:  # a warning between thermo lines
            continue
    return sections


def _column(columns: list[str], *names: str) -> int | None:
    lower = [c.lower() for c in columns]
    for name in names:
        if name.lower() in lower:
            return lower.index(name.lower())
    return None


def progress(deck_text: str, log_text: str, silent_s: float = 0.0) -> Progress:
    """Simulated time, target and wall time left of a run from its deck and its (partial) log."""
    dt, runs = deck_plan(deck_text)
    sections = [s for s in thermo_sections(log_text) if s["rows"]]
    if not sections:
        target = dt * sum(n for n, upto in runs if not upto) if dt and runs else None
        return Progress(None, target, None, None, silent_s)
    k = len(sections) - 1  # the run command under way
    sec = sections[k]
    i_step = _column(sec["columns"], "Step")
    i_time = _column(sec["columns"], "Time")
    i_left = _column(sec["columns"], "CPULeft", "cpuremain")
    rows = sec["rows"]
    step_now = rows[-1][i_step]
    time_now = rows[-1][i_time] if i_time is not None else (step_now * dt if dt else None)
    start = rows[0][i_step]
    # steps left: the rest of this run, then every later run in full
    if k < len(runs):
        n, upto = runs[k]
        end = n if upto else start + n
        steps_left, cursor = max(0.0, end - step_now), end
        for m, u in runs[k + 1:]:  # later runs in full (from where this one would end)
            steps_left += max(0, (m if u else cursor + m) - cursor)
            cursor = m if u else cursor + m
        target = time_now + steps_left * dt if dt and time_now is not None else None
    else:  # more thermo sections than run commands: a deck this reader does not understand
        end, steps_left, target = None, None, None
    # wall time of each line of this run, from cpuremain = elapsed * (end - step) / (step - start)
    walls = []
    if i_left is not None and end is not None:
        for row in rows:
            done, remaining = row[i_step] - start, end - row[i_step]
            if done > 0 and remaining > 0 and row[i_left] > 0:
                walls.append((row[i_left] * done / remaining, row[i_time] if i_time is not None else row[i_step] * dt))
    rate = None
    recent = walls[-RECENT_LINES:]
    if len(recent) >= 2 and recent[-1][0] > recent[0][0]:
        rate = (recent[-1][1] - recent[0][1]) / (recent[-1][0] - recent[0][0])
    if rate and rate > 0 and steps_left is not None and dt:
        left = steps_left * dt / rate
    elif i_left is not None:  # LAMMPS's own estimate for the current run command
        left = rows[-1][i_left]
    else:
        left = None
    if left is not None:
        left = max(0.0, left - silent_s)
    return Progress(time_now, target, rate, left, silent_s)


def _scratch(parent: Path, pattern: str) -> Path | None:
    """The scratch folder of ``pattern`` under ``parent`` whose log changed last (None if no log)."""
    logs = [p / "log.lammps" for p in parent.glob(pattern) if (p / "log.lammps").exists()]
    return max(logs, key=lambda p: p.stat().st_mtime).parent if logs else None


def _running(kind: str, label: str, folder: Path, deck_name: str, now: float) -> RunStatus:
    log = folder / "log.lammps"
    deck = folder / deck_name
    silent = max(0.0, now - log.stat().st_mtime)
    prog = progress(deck.read_text(errors="replace") if deck.exists() else "", log.read_text(errors="replace"),
                    silent)
    return RunStatus(kind, label, "running", folder, prog)


def packing_status(case: Case, results: Path, now: float | None = None) -> RunStatus:
    """Settling of the packing of ``case``."""
    folder = results / "packings" / case.fidelity / case.packing
    label = f"packings/{case.fidelity}/{case.packing}"
    if (folder / "settled.restart").exists():
        return RunStatus("settle", label, "done")
    scratch = _scratch(folder, ".settled.restart.run-*")
    if scratch is not None:
        return _running("settle", label, scratch, "in.settle.lmp", time.time() if now is None else now)
    return RunStatus("settle", label, "waiting")


def flow_status(case: Case, results: Path, now: float | None = None) -> RunStatus:
    """The flow run (slope [+ flat]) of ``case``."""
    folder = results / case.scene / case.name
    label = f"{case.scene}/{case.name}"
    if (folder / "lammps").is_dir():
        return RunStatus("flow", label, "done")
    scratch = _scratch(folder, ".lammps.run-*")
    if scratch is not None:
        return _running("flow", label, scratch, "in.flow.lmp", time.time() if now is None else now)
    return RunStatus("flow", label, "waiting")


def workflow_status(config: dict, results, now: float | None = None) -> list[RunStatus]:
    """Every LAMMPS run of ``config`` (validated): packings first, then cases, in config order."""
    results = Path(results)
    cases = cases_from_config(config)
    out = [packing_status(c, results, now) for c in packings_from_cases(cases).values()]
    return out + [flow_status(c, results, now) for c in cases]


def _duration(seconds: float) -> str:
    seconds = float(seconds)
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def describe(status: RunStatus) -> str:
    """One line: label, state and, for a running run, its progress and the time left."""
    text = f"{status.label:<40} {status.state:<8}"
    p = status.progress
    if p is None:
        return text.rstrip()
    if p.time_s is None:
        text += " started, no thermo line yet"
    elif p.target_s:
        text += f" t = {p.time_s:.4g} s of at most {p.target_s:.4g} s ({100 * p.time_s / p.target_s:.0f} %)"
    else:
        text += f" t = {p.time_s:.4g} s"
    if p.left_s is not None:
        text += f", at most ~{_duration(p.left_s)} left"
        if p.rate:
            text += f" ({p.rate:.3g} simulated s per wall s)"
    if p.silent_s > STALE_S:
        text += f"; log silent for {_duration(p.silent_s)}: is LAMMPS still running?"
    return text


def report(statuses: list[RunStatus]) -> str:
    """The table printed by ``python -m analysis.dem.status``, with a count per state."""
    lines = [describe(s) for s in statuses]
    counts = {state: sum(s.state == state for s in statuses) for state in ("done", "running", "waiting")}
    lines.append(", ".join(f"{n} {state}" for state, n in counts.items()) + f" (of {len(statuses)} LAMMPS runs)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.dem.status", description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="?", default="results", help="results folder (default: ./results)")
    parser.add_argument("--configfile", default=str(DEFAULT_CONFIG),
                        help=f"config of the workflow (default: {DEFAULT_CONFIG.relative_to(ROOT)})")
    args = parser.parse_args(argv)
    try:
        config = load_config(args.configfile)
    except (OSError, ValueError) as exc:
        print(f"{args.configfile}: {exc}", file=sys.stderr)
        return 2
    print(report(workflow_status(config, args.results)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
