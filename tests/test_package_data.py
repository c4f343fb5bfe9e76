"""The fitted maps the package reads at import are package data, and equal the bench's summaries.

analysis.dem.cost reads ``analysis/dem/data/cost_model.json`` and analysis.dem.stability
``analysis/dem/data/stability_map.json``; the benchmark suite writes ``bench/results/*.json`` and
its rule ``package_data`` copies them into the package (bench/rules/performance.smk).  An installed
(non-editable) package has no ``bench/`` folder: it must carry its own copies.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.dem import cost, stability

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DATA = ROOT / "analysis" / "dem" / "data"
FITTED = {"cost_model.json": cost, "stability_map.json": stability}


@pytest.mark.parametrize("name", sorted(FITTED))
def test_the_package_copy_is_the_bench_summary(name):
    package, bench = PACKAGE_DATA / name, ROOT / "bench" / "results" / name
    assert package.read_bytes() == bench.read_bytes(), (
        f"{package.relative_to(ROOT)} differs from {bench.relative_to(ROOT)}: copy the bench's summary into the "
        f"package with `{FITTED[name].REGENERATE}` (add `--allowed-rules package_data -f` to copy without "
        "refitting)")


def test_the_modules_read_the_package_copy():
    assert cost.MODEL_FILE == PACKAGE_DATA / "cost_model.json"
    assert stability.MAP_FILE == PACKAGE_DATA / "stability_map.json"
    # the constants come from that file (one value each, not a second copy somewhere else)
    model = json.loads(cost.MODEL_FILE.read_text())
    assert cost.CPU_OVERHEAD_S == model["flow"]["overhead_s"]
    smap = json.loads(stability.MAP_FILE.read_text())
    assert stability.OVERLAP_EXPONENT == smap["overlap"]["exponent"]
    for name, module in FITTED.items():
        assert name in module.REGENERATE and "analysis/dem/data" in module.REGENERATE


def test_a_built_package_imports_without_the_bench_folder(tmp_path):
    """setuptools' build of the package (pyproject.toml's packages and package-data) alone, away
    from the repository: the modules that read the maps at import load."""
    src, lib = tmp_path / "src", tmp_path / "lib"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for pkg in ("theory", "analysis"):
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    build = subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "-q", "build_py",
                            "--build-lib", str(lib)], cwd=src, capture_output=True, text=True, timeout=120)
    assert build.returncode == 0, build.stderr[-2000:]
    assert sorted(p.name for p in (lib / "analysis" / "dem" / "data").glob("*.json")) == sorted(FITTED)
    probe = ("import analysis.dem.cost as c, analysis.dem.stability as s; "
             "print(c.MODEL_FILE); print(s.MAP_FILE); print(c.CPU_OVERHEAD_S)")
    run = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(lib), "HOME": str(tmp_path)})
    assert run.returncode == 0, run.stderr[-2000:]
    model_file, map_file, overhead = run.stdout.split()
    assert Path(model_file) == lib / "analysis" / "dem" / "data" / "cost_model.json"
    assert Path(map_file) == lib / "analysis" / "dem" / "data" / "stability_map.json"
    assert float(overhead) == cost.CPU_OVERHEAD_S
