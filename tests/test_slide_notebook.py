"""The slide notebook runs on a deposit made by one tiny slide (nbclient, kernel "python3")."""
from __future__ import annotations

from pathlib import Path

import pytest

from analysis.dem import slide
from analysis.post.slide import write_slide_deposit
from analysis.scenes import slide_cases_from_config, validate_config

# a tiny slide runs LAMMPS before the notebook opens its deposit
pytestmark = pytest.mark.lammps

ROOT = Path(__file__).resolve().parent.parent
nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

FAST = {"fast": {"E": 1.31e10, "dt_factor": 40, "pair_style": "gran/hertz/history", "skin_d": 0.6}}


def run_notebook(deposit: Path) -> tuple[str, int]:
    """Execute notebooks/slide_deposit.ipynb on ``deposit``: its printed text and its image count."""
    nb = nbformat.read(ROOT / "notebooks" / "slide_deposit.ipynb", as_version=4)
    params = [c for c in nb.cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert params, "no cell tagged 'parameters'"
    params[0].source += f"\nDEPOSIT = Path({str(deposit)!r})\n"
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=120,
                                     resources={"metadata": {"path": str(ROOT / "notebooks")}})
    client.execute()
    text = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                     if o.get("output_type") == "stream")
    images = sum(1 for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {}))
    return text, images


def test_slide_notebook_runs_on_a_tiny_slide(tmp_path):
    from jupyter_client.kernelspec import KernelSpecManager

    if "python3" not in KernelSpecManager().find_kernel_specs():
        pytest.skip('no Jupyter kernel "python3": run `.venv/bin/python -m ipykernel install --sys-prefix --name python3`')
    config = validate_config({"fidelities": FAST, "slide": {"nb": {"fidelity": "fast", "H_d": [16], "theta": [30],
                                                                   "thickness_ratio": 0.25}}})
    case = slide_cases_from_config(config)[0]
    slide.write_initial(case, tmp_path / "initial.data", tmp_path / "in.slide.lmp")
    slide.run_slide(case, tmp_path / "in.slide.lmp", tmp_path / "initial.data", tmp_path / "lammps")
    metrics = write_slide_deposit(case, tmp_path / "lammps", tmp_path / "deposit.h5")
    text, images = run_notebook(tmp_path / "deposit.h5")
    assert str(tmp_path / "deposit.h5") in text and "Eq. 22" in text and "Eq. 24" in text
    assert f"stored {metrics['alpha_fit_deg']:.3f} deg, refitted here {metrics['alpha_fit_deg']:.3f} deg" in text
    assert images >= 3
