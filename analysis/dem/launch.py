"""Run one LAMMPS deck safely: in a scratch folder, checked, then moved into place.

A failed run (LAMMPS error, lost atoms, NaN, our own ``LONGRUNOUT ERROR``
checks, grains overlapping more than allowed) raises :class:`LammpsRunError`
naming the case and the likely cause, and leaves no result behind: outputs
are only renamed into place after every check has passed.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from analysis.dem.lammps_output import read_log
from analysis.dem.lammps_runtime import lmp_executable, mpirun_executable


class LammpsRunError(RuntimeError):
    """A LAMMPS run that failed or produced results that must not be used."""


def likely_cause(log_text: str, label: str, numerics: dict | None = None) -> str:
    """One sentence on what most likely went wrong, from the log text."""
    fid = ""
    if numerics:
        fid = f" (E={numerics.get('E'):.3g} Pa, dt_factor={numerics.get('dt_factor')})"
    if "Lost atoms" in log_text or "Out of range atoms" in log_text:
        return (f"{label}: grains left the box: the time step is probably too large for this "
                f"stiffness{fid}; lower dt_factor or raise E")
    if "nan" in log_text.lower().split("error")[-1] or "Non-numeric" in log_text:
        return f"{label}: the integration blew up (NaN){fid}: lower dt_factor"
    if "not settled" in log_text:
        return f"{label}: the layer did not come to rest while settling; check the damping or the box"
    if "on the slope" in log_text and "travelled only" in log_text:
        return (f"{label}: the layer barely moved on the slope: theta is probably below the angle "
                f"of repose of these grains, or duration_s is too short")
    if "not steady after" in log_text:
        line = next((ln for ln in log_text.splitlines() if "not steady after" in ln), "")
        detail = line.split("LONGRUNOUT ERROR:", 1)[-1].strip().strip("'\"")
        return (f"{label}: v_COM did not become steady within duration_s ({detail}); raise duration_s "
                f"(or steady_tol); a mean v_COM near zero means the layer stopped (theta below the "
                f"angle of repose of this thickness)")
    if "on the flat plane" in log_text:
        return f"{label}: the layer was still moving at the end of the flat stage: raise flat_max_s"
    return f"{label}: LAMMPS failed; see the log"


def run_deck(
    deck_text: str,
    deck_name: str,
    inputs: dict[str, Path],
    dest: Path,
    ranks: int = 1,
    mpi: str = "mpirun",
    label: str = "",
    numerics: dict | None = None,
    log_stream=None,
) -> tuple[Path, dict]:
    """Run ``deck_text`` with ``mpi -n ranks lmp`` in a scratch folder next to ``dest``.

    ``inputs`` are linked into the scratch folder under their keys.  Returns
    the scratch folder (the caller checks and then calls :func:`publish`) and
    the facts of the LAMMPS log.  Raises :class:`LammpsRunError` on failure,
    after removing the scratch folder.
    """
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{dest.name}.run-", dir=dest.parent))
    try:
        (work / deck_name).write_text(deck_text)
        for name, src in inputs.items():
            os.symlink(Path(src).resolve(), work / name)
        lmp = lmp_executable()
        if ranks > 1 or mpi != "mpirun":
            launcher = mpirun_executable() if mpi == "mpirun" else mpi
            cmd = [launcher, "-n", str(ranks), lmp]
        else:
            cmd = [lmp]
        cmd += ["-in", deck_name, "-log", "log.lammps", "-echo", "none"]
        start = time.monotonic()
        # One OpenMP thread per rank: snakemake exports OMP_NUM_THREADS = threads,
        # and OpenMP threads gave nothing here (pair granular has no /omp style).
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        proc = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        wall = time.monotonic() - start
        if log_stream is not None:
            log_stream.write(f"$ {' '.join(cmd)}   (in {work})\n")
            log_stream.write(proc.stdout)
            log_stream.flush()
        log_file = work / "log.lammps"
        info = read_log(log_file) if log_file.exists() else {"errors": ["no log.lammps"], "markers": []}
        info["wall_s"] = wall
        info["command"] = cmd
        if proc.returncode != 0 or info["errors"]:
            text = proc.stdout + (log_file.read_text(errors="replace") if log_file.exists() else "")
            detail = "; ".join(info["errors"][-3:]) or f"exit code {proc.returncode}"
            raise LammpsRunError(f"{likely_cause(text, label, numerics)}. LAMMPS said: {detail}")
        return work, info
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise


def publish(work: Path, outputs: dict[str, Path]) -> None:
    """Move ``work/<name>`` to each destination (rename: atomic on one filesystem)."""
    for name, target in outputs.items():
        src = work / name
        if not src.exists():
            raise LammpsRunError(f"LAMMPS did not write {name}")
    for name, target in outputs.items():
        target = Path(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(work / name, target)
    shutil.rmtree(work, ignore_errors=True)


def publish_dir(work: Path, dest: Path) -> None:
    """Make the scratch folder ``work`` itself the output folder ``dest`` (one rename)."""
    dest = Path(dest)
    if dest.exists():  # a previous result snakemake is replacing
        shutil.rmtree(dest)
    os.replace(work, dest)


def check_overlap(overlap: dict, d: float, max_overlap_d: float, label: str, numerics: dict) -> None:
    """Fail if the largest overlap seen exceeds ``max_overlap_d`` grain diameters."""
    ratio = overlap["max_overlap"] / d
    if not math.isfinite(ratio) or ratio > max_overlap_d:
        raise LammpsRunError(
            f"{label}: largest grain overlap {ratio:.3f} d exceeds max_overlap_d = {max_overlap_d} "
            f"(E={numerics['E']:.3g} Pa, dt_factor={numerics['dt_factor']}): the contacts are too soft "
            f"for this layer or the time step too large; raise E or lower dt_factor"
        )


def write_json(path, payload: dict) -> None:
    """Write ``payload`` as JSON atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=True, default=float) + "\n")
    os.replace(tmp, path)
