# Python helpers shared by the rules: config validation and the cases table.
from pathlib import Path

from snakemake.utils import validate

from analysis.dem.cost import expected_cpu_seconds, runtime_minutes
from analysis.dem.stability import check_cases
from analysis.scenes import cases_from_config, packings_from_cases


validate(config, "../schemas/config.schema.yaml")

# One row per LAMMPS run, keyed by (scene, case); one per shared packing.
CASES = {(c.scene, c.name): c for c in cases_from_config(config)}
check_cases(config, list(CASES.values()))  # refuse settings outside the measured stable map
PACKINGS = packings_from_cases(list(CASES.values()))
RANKS = config["ranks"]
TEMPLATES = Path(workflow.basedir) / "lammps_inputs"
# Decks are re-rendered when the code that turns settings into numbers changes.
RENDER_CODE = [Path(workflow.basedir) / "analysis" / "dem" / name for name in ("decks.py", "contact.py", "packing.py")]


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


# ----- science targets: which configured cases feed which figure ------------


def _has_profiles(case) -> bool:
    return case.outputs.get("profiles_every_s") is not None


def select_cases(cases) -> dict:
    """Which configured cases (``analysis.scenes.Case``) feed which science target.

    steady: steady-scene cases with profiles (calibration); acceleration: Figure 3;
    deceleration: the thickest deceleration case with profiles (Figure 4) or None;
    runout: every slope+flat case with H_com of the runout and deceleration scenes (Figure 5).
    """
    cases = list(cases)
    by = lambda scene: [c for c in cases if c.scene == scene]  # noqa: E731
    dec = [c for c in by("deceleration") if c.has_flat and _has_profiles(c)]
    return {
        "steady": [c for c in by("steady") if _has_profiles(c)],
        "acceleration": by("acceleration"),
        "deceleration": max(dec, key=lambda c: (c.h_d, c.H_com or 0.0)) if dec else None,
        "runout": [c for s in ("runout", "deceleration") for c in by(s) if c.has_flat and c.H_com is not None],
    }


def case_paths(cases, name) -> list[str]:
    """results/<scene>/<case>/<name> for each case (None entries skipped)."""
    return [f"results/{c.scene}/{c.name}/{name}" for c in cases if c is not None]


def science_targets(sel: dict) -> list[str]:
    """Figure and table paths for the scenes present; nothing without >= 2 steady angles."""
    if len({c.theta for c in sel["steady"]}) < 2:
        return []
    out = ["results/calibration/rheology.json", "results/figures/mu_of_I.png"]
    if sel["acceleration"]:
        out += ["results/figures/fig3_com_velocity.png", "results/tables/fig3_errors.csv",
                "results/tables/fig3_errors.md"]
    if sel["deceleration"] is not None:
        out += ["results/figures/fig4_flat_profiles.png"]
    if sel["runout"]:
        out += ["results/figures/fig5_flat_distance.png", "results/tables/fig5_runout.csv",
                "results/tables/fig5_runout.md"]
    return out


def provenance_of(cases) -> str:
    """Which config produced a figure, for its report caption (a params entry of the rule)."""
    cases = [c for c in cases if c is not None]
    parts = []
    for scene in dict.fromkeys(c.scene for c in cases):
        cs = [c for c in cases if c.scene == scene]
        fids = {c.fidelity: c.numerics for c in cs}
        fid = "; ".join(f"fidelity '{n}' (E = {num.get('E', 'default')} Pa, dt_factor {num.get('dt_factor', 'default')})"
                        for n, num in fids.items())
        parts.append(f"scene '{scene}' [{', '.join(c.name for c in cs)}], {fid}")
    return "; ".join(parts) or "no cases"
