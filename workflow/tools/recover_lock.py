"""Remove Snakemake's directory lock when the run that held it is gone.

After a SIGKILL or a power loss Snakemake leaves its lock in ``.snakemake/locks/``
and the next ``snakemake`` refuses to start ("Directory cannot be locked ...
--unlock").  ``make run`` and ``make paper`` call this first: when locks exist
and no live snakemake process works in this directory, it runs
``snakemake --unlock`` and says so.  A live snakemake keeps its lock.

    python workflow/tools/recover_lock.py [--directory DIR] [--snakefile FILE] [--snakemake PATH]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path


def lock_files(directory: Path) -> list[Path]:
    """Snakemake's lock files of ``directory`` (empty when it is not locked)."""
    locks = directory / ".snakemake" / "locks"
    return sorted(locks.glob("*.lock")) if locks.is_dir() else []


def live_snakemake_pids(directory: Path, proc: Path = Path("/proc")) -> list[int]:
    """PIDs of running snakemake processes whose working directory is ``directory``."""
    here = directory.resolve()
    pids = []
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            cwd = Path(os.readlink(entry / "cwd")).resolve()
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if any(Path(a.decode(errors="replace")).name == "snakemake" or a.endswith(b"snakemake/__main__.py")
               for a in argv[:3]) and cwd == here:
            pids.append(int(entry.name))
    return pids


def recover(directory: Path, snakemake: str, snakefile: Path | None = None) -> str:
    """Unlock ``directory`` if it is locked by no live process; returns what was done."""
    locks = lock_files(directory)
    if not locks:
        return "not locked"
    alive = live_snakemake_pids(directory)
    if alive:
        return f"locked by a running snakemake (pid {', '.join(map(str, alive))}): left alone"
    cmd = [snakemake, "--unlock", "--directory", str(directory)]
    if snakefile is not None:
        cmd += ["--snakefile", str(snakefile)]
    subprocess.run(cmd, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return (f"recovered: removed a stale Snakemake lock ({len(locks)} lock file(s)) left by a run that "
            f"was killed; its incomplete jobs rerun (and resume from their checkpoints)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--directory", type=Path, default=Path.cwd())
    ap.add_argument("--snakemake", default=str(Path(sys.executable).with_name("snakemake")))
    ap.add_argument("--snakefile", type=Path, default=None, help="default: the one snakemake finds in DIR")
    args = ap.parse_args(argv)
    message = recover(args.directory, args.snakemake, args.snakefile)
    if message != "not locked":
        print(f"recover_lock: {message}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
