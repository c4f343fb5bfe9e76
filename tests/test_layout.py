"""The package layout shows the flow of a case, and imports run one way only.

theory <- analysis.scenes <- analysis.dem <- analysis.post <- analysis.science
(a module may import its own layer and any layer to its left, never one to its right;
``theory`` imports nothing of the project).
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ["theory", "analysis.scenes", "analysis.dem", "analysis.post", "analysis.science"]


def layer_of(module: str) -> int | None:
    """Index in LAYERS of a dotted module name of the project (None for third-party)."""
    for i in reversed(range(len(LAYERS))):
        if module == LAYERS[i] or module.startswith(LAYERS[i] + "."):
            return i
    return None


def project_imports(path: Path) -> list[str]:
    """Dotted names of every project module imported by ``path`` (top level or inside functions)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import: resolve against the package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names.append(mod)
            names += [f"{mod}.{a.name}" for a in node.names]  # "from analysis.dem import decks"
    return [n for n in names if layer_of(n) is not None]


SOURCES = sorted(p for pkg in ("theory", "analysis") for p in (ROOT / pkg).rglob("*.py"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_run_one_way(path):
    module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
    own = layer_of("analysis.scenes" if module == "analysis" else module)  # the package's own __init__
    assert own is not None, f"{path} is outside the layers {LAYERS}"
    bad = [name for name in project_imports(path) if layer_of(name) > own]
    assert not bad, f"{path.relative_to(ROOT)} ({LAYERS[own]}) imports a later layer: {bad}"


def test_the_checker_sees_a_wrong_way_import(tmp_path, monkeypatch):
    """The rule can fail: a dem module importing science is caught."""
    fake = ROOT / "analysis" / "dem" / "_probe_wrong_way.py"
    try:
        fake.write_text("from analysis.science import figures\n")
        assert [n for n in project_imports(fake) if layer_of(n) > layer_of("analysis.dem")]
    finally:
        fake.unlink()


def test_stages_of_the_flow_are_folders():
    for folder in ("dem", "post", "science"):
        assert (ROOT / "analysis" / folder / "__init__.py").exists()
    assert not list((ROOT / "analysis").glob("[!_]*.py")) == [], "analysis/scenes.py expected at the top"
    top = sorted(p.name for p in (ROOT / "analysis").glob("*.py"))
    assert top == ["__init__.py", "scenes.py"], f"modules outside dem/post/science: {top}"
