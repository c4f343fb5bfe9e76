"""`make paper`'s timed run (lrobench.performance.default_run), on a one-case config in tmp_path."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent

ONE_CASE = {
    "fidelities": {"tiny": {"E": 1.31e9, "dt_factor": 10, "max_overlap_d": 0.05}},
    "scenes": {"acceleration": {"fidelity": "tiny", "stages": "slope", "slope_stop": "duration", "duration_s": 1.0,
                                "h_d": [8], "theta": [24], "width_d": [8], "outputs": {"com_every_s": 0.05}}},
}


@pytest.mark.workflow
@pytest.mark.lammps
def test_timed_run_records_wall_and_lammps_time(tmp_path):
    config = tmp_path / "one.yaml"
    config.write_text(yaml.safe_dump(ONE_CASE))
    out = tmp_path / "paper_run.json"
    subprocess.run([sys.executable, "-m", "lrobench.performance.default_run", "--configfile", str(config),
                    "--json", str(out), "--cores", "1", "--log", str(tmp_path / "run.log"),
                    "--directory", str(tmp_path / "work")], cwd=ROOT / "bench", check=True, timeout=300)
    record = json.loads(out.read_text())
    assert record["cases"] == 1 and record["packings"] == 1
    assert 0 < record["lammps_loop_s"] < record["wall_s"] * record["cores"] + 1
    assert record["date"].startswith("20") and record["machine"]
    assert (tmp_path / "work" / "results" / "acceleration" / "h8" / "com.h5").exists()
