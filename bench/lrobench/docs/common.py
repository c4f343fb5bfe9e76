"""Helpers of every section of docs/performance.md (which summary file a study gave, how a number
is printed) and its first section, the machine and the method.
"""
from __future__ import annotations

import math
from pathlib import Path

from lrobench.tables import num, read_csv


SUITE_CMD = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1"


def summary_file(files: dict, study: str, name: str) -> Path | None:
    for p in files.get(study, []):
        if Path(p).name == name:
            return Path(p)
    return None


def present(files: dict, study: str, *names: str) -> bool:
    """True when every file ``names`` of ``study`` was given and exists (older runs lack newer studies)."""
    return all((p := summary_file(files, study, name)) is not None and p.exists() for name in names)


def date_range(rows) -> str:
    ds = sorted(str(r["date"])[:10] for r in rows if r.get("date"))
    return ds[0] if ds[0] == ds[-1] else f"{ds[0]} to {ds[-1]}"


def pct(m: float, se: float) -> str:
    return f"{100 * m:+.2f} % ± {100 * se:.2f} %" if math.isfinite(se) else f"{100 * m:+.2f} %"


def is_true(v) -> bool:
    return v is True or v == "True"


def overlap_cell(text) -> str:
    """An overlap cell: 4 decimals, empty when the run did not get that far."""
    v = num(text)
    return f"{v:.4f}" if math.isfinite(v) else ""


def machine_section(files: dict) -> list[str]:
    rows = []
    for study, name in (("pareto", "pareto_runs.csv"), ("validation", "validation_runs.csv"),
                        ("scaling", "scaling.csv"), ("stability", "stability.csv"), ("restitution", "restitution.csv")):
        if present(files, study, name):
            rows += read_csv(summary_file(files, study, name))
    machines = sorted({r["machine"] for r in rows if r.get("machine")})
    lammps = sorted({r["lammps"] for r in rows if r.get("lammps")})
    return [
        "## Machine and method", "",
        f"* Machine: {'; '.join(machines) or 'not recorded'} (each summary file names it in its `machine` "
        "column, with the date of every measurement in `date`).",
        f"* LAMMPS: {'; '.join(lammps) or 'not recorded'} (the PyPI wheel), serial `lmp` unless a table says "
        "otherwise.",
        f"* Measured: {date_range(rows) if rows else 'not recorded'}.",
        "* Every LAMMPS run goes through the project's own run path: the case is a row of "
        "`analysis.scenes.cases_from_config` (the suite's config uses the project's schema), "
        "`analysis.dem.simulate.write_initial_packing` -> `settle` -> `render_flow` -> `run_flow`, "
        "decks from `lammps_inputs/` only.",
        "* **CPU time** = user + sys of the LAMMPS processes of one run (`getrusage(RUSAGE_CHILDREN)` in the "
        "process that started them); unlike wall time it is hardly disturbed by other jobs on the same cores.",
        "* **Common random numbers**: the settled packing depends only on (fidelity, h, width, seed); in a "
        "study every fidelity flows from the packing settled once per seed with the study's reference "
        "fidelity, so differences between fidelities are paired seed by seed. ± is the standard error "
        "over seeds (standard deviation / sqrt(n)).",
        "",
    ]
