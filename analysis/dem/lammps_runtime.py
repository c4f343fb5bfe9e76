"""Where the LAMMPS wheel's binaries and libraries live, in one place.

The PyPI ``lammps[mpi]`` wheel links ``liblammps.so`` against MPICH's
``libmpi.so.12``, which the ``mpich`` wheel installs into ``<venv>/lib``, a
folder the dynamic loader does not search.  The ``lmp`` launcher script adds it
to ``LD_LIBRARY_PATH`` for its child process, but ``import lammps`` in Python
fails with ``libmpi.so.12: cannot open shared object file``.  Setting
``LD_LIBRARY_PATH`` after the interpreter has started has no effect on
``dlopen``, so :func:`import_lammps` loads the library by its full path with
``RTLD_GLOBAL`` first; the loader then finds the soname already present.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import sys
from pathlib import Path

_MPI_SONAME = "libmpi.so.12"


def mpi_library_dir() -> Path | None:
    """Folder holding the wheel's ``libmpi.so.12`` (``<prefix>/lib``), or None."""
    for prefix in (sys.prefix, os.path.dirname(os.path.dirname(sys.executable))):
        candidate = Path(prefix) / "lib" / _MPI_SONAME
        if candidate.exists():
            return candidate.parent
    return None


def import_lammps():
    """Import and return the ``lammps`` Python module, preloading MPICH if needed."""
    libdir = mpi_library_dir()
    if libdir is not None:
        ctypes.CDLL(str(libdir / _MPI_SONAME), mode=ctypes.RTLD_GLOBAL)
    import lammps  # noqa: PLC0415  (import only after the preload)

    return lammps


def _venv_tool(name: str) -> str:
    """Path of the wheel's ``name`` launcher next to this interpreter (falls back to PATH)."""
    local = Path(sys.executable).with_name(name)
    if local.exists():
        return str(local)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"{name} not found: install the project (make venv) first")
    return found


def lmp_executable() -> str:
    """Path of the ``lmp`` launcher (LAMMPS from the wheel)."""
    return _venv_tool("lmp")


def mpirun_executable() -> str:
    """Path of MPICH's ``mpirun`` from the wheel."""
    return _venv_tool("mpirun")
