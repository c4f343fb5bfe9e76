# Python helpers shared by the rules: config validation and the cases table.
from pathlib import Path

from snakemake.utils import validate

from analysis.cost import expected_cpu_seconds, runtime_minutes
from analysis.scenes import cases_from_config, check_stability, packings_from_cases


validate(config, "../schemas/config.schema.yaml")

# One row per LAMMPS run, keyed by (scene, case); one per shared packing.
CASES = {(c.scene, c.name): c for c in cases_from_config(config)}
check_stability(config, list(CASES.values()))  # refuse settings outside the measured stable map
PACKINGS = packings_from_cases(list(CASES.values()))
RANKS = config["ranks"]
TEMPLATES = Path(workflow.basedir) / "lammps_inputs"
# Decks are re-rendered when the code that turns settings into numbers changes.
RENDER_CODE = [Path(workflow.basedir) / "analysis" / name for name in ("decks.py", "contact.py", "packing.py")]


wildcard_constraints:
    scene="|".join(sorted({scene for scene, _ in CASES})) or "NONE",
    case=r"h[0-9.]+(_[a-zA-Z]+[0-9.eE+-]+)*",
    fidelity=r"[A-Za-z0-9_-]+",
    packing=r"h[0-9.]+_w[0-9.]+_s[0-9]+",


def case_of(wildcards):
    """The Case row of a (scene, case) wildcard pair; a clear error if unknown."""
    key = (wildcards.scene, wildcards.case)
    if key not in CASES:
        known = ", ".join(sorted(name for scene, name in CASES if scene == wildcards.scene))
        raise ValueError(f"no case '{wildcards.case}' in scene '{wildcards.scene}' (known: {known})")
    return CASES[key]


def settings_of(case, packing=False):
    """The settings of a case (or of its packing) as one JSON string: a params
    entry whose change makes snakemake rerun the rule (rerun trigger 'params';
    snakemake does not look inside the Case object itself)."""
    import json

    attrs = case.packing_attributes() if packing else case.attributes()
    return json.dumps(attrs, sort_keys=True, default=str)


def packing_of(wildcards):
    """A representative Case of a shared packing (fidelity, h, width, seed)."""
    return PACKINGS[(wildcards.fidelity, wildcards.packing)]


def packing_dir(case):
    return f"results/packings/{case.fidelity}/{case.packing}"


def case_outputs(case):
    """Result files of one case: only what its scene asks for."""
    base = f"results/{case.scene}/{case.name}"
    files = [f"{base}/com.h5"]
    if case.outputs["profiles_every_s"] is not None:
        files.append(f"{base}/profiles.h5")
    if case.outputs["dumps_every_s"] is not None:
        files.append(f"{base}/profiles_dump.h5")
    return files


def all_case_outputs():
    return [path for case in CASES.values() for path in case_outputs(case)]
