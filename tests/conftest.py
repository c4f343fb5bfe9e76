"""Shared fixtures: the tiny scene run once through snakemake for the session."""
from __future__ import annotations

from pathlib import Path

import pytest

from snake_helpers import TINY, run_snakemake


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """Working directory in which the tiny scene has been run by `snakemake -j2`."""
    work = tmp_path_factory.mktemp("tiny")
    run_snakemake(work, "--configfile", str(TINY), "-j2")
    return work


@pytest.fixture()
def tiny_config_dict():
    import yaml

    return yaml.safe_load(TINY.read_text())
