"""Timings of the SLURM smoke test, printed in pytest's terminal summary."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # lets the test `import cluster`

_TIMINGS = pytest.StashKey[dict]()


@pytest.fixture(scope="session")
def slurm_timings(request) -> dict:
    return request.config.stash.setdefault(_TIMINGS, {})


def pytest_terminal_summary(terminalreporter, config):
    timings = config.stash.get(_TIMINGS, None)
    if timings:
        terminalreporter.section("slurm smoke timings")
        for k, v in timings.items():
            v = f"{v:.1f} s" if isinstance(v, float) else v
            terminalreporter.write_line(f"{k:32s} {v}")
