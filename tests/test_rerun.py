"""Every setting that changes a run reruns it, and nothing else: `snakemake -n` after one edit.

The tiny config is run once (the session's ``tiny_run``); then each kind of key
is edited in a copy of the config and the jobs snakemake plans are compared with
the jobs that key affects.
"""
from __future__ import annotations

import copy
import re

import pytest
import yaml

from analysis.scenes import cases_from_config, validate_config

from snake_helpers import TINY, run_snakemake

pytestmark = pytest.mark.workflow

# Science rules fed by each scene's com.h5 (workflow/rules/common.smk, select_cases);
# a new rheology.json reruns every figure that uses it.
# paper_claims reads the Figure 3 and 5 tables, the deceleration profiles and the calibration; the figures'
# slip law is chosen on Figure 3's plateaus (slip_choice), so a new acceleration case reruns every figure
FIGURES = {"slip_choice", "fig3", "fig4", "fig5", "paper_claims"}
SCIENCE = {"steady": {"calibrate"} | FIGURES, "acceleration": FIGURES, "deceleration": {"fig4", "fig5", "paper_claims"}}
LAMMPS = ("render_flow", "run_flow", "com_series")
ANALYSIS = ("com_series",)


def planned(workdir, config: dict, tmp_path) -> set[str]:
    """Jobs of `snakemake -n` for ``config``: 'rule' or 'rule:<wildcard values>'."""
    path = tmp_path / "edited.yaml"
    path.write_text(yaml.safe_dump(config))
    # config edits only: the "code" trigger (a script edited since the run) is not under test
    proc = run_snakemake(workdir, "--configfile", str(path), "-n", "--rerun-triggers", "mtime", "params", "input")
    jobs, rule = set(), None
    for line in (proc.stdout + "\n").splitlines():
        if m := re.match(r"^(?:local)?rule (\w+):$", line):
            rule = m.group(1)
            jobs.add(rule)
        elif rule and (m := re.match(r"^\s+wildcards: (.*)$", line)):
            jobs.discard(rule)
            values = [part.split("=", 1)[1] for part in m.group(1).split(", ")]
            jobs.add(f"{rule}:{'/'.join(values)}")
        elif not line.strip():
            rule = None
    return jobs


def expected(config: dict, scenes, rules=LAMMPS, packings=False) -> set[str]:
    """The jobs of the cases of ``scenes`` (their packings too if ``packings``), their science and `all`."""
    cases = [c for c in cases_from_config(validate_config(config)) if c.scene in scenes]
    jobs = set()
    for c in cases:
        label = f"{c.scene}/{c.name}"
        jobs |= {f"{r}:{label}" for r in rules}
        if c.outputs["profiles_every_s"] is not None:
            jobs.add(f"depth_profiles:{label}")
        if c.outputs["dumps_every_s"] is not None:
            jobs.add(f"dump_profiles:{label}")
            if c.scene == "deceleration":  # the grain picture and the animation, from the dump and com.h5
                jobs |= {f"grain_picture:{label}", f"animation:{label}"}
        if packings:
            jobs |= {f"initial_packing:{c.fidelity}/{c.packing}", f"settle:{c.fidelity}/{c.packing}"}
    for scene in {c.scene for c in cases}:
        jobs |= SCIENCE.get(scene, set())
    return jobs | {"all"} if jobs else jobs


def _edit(path: str, change):
    def mutate(config):
        *parents, last = path.split(".")
        node = config
        for key in parents:
            node = node[key]
        node[last] = change(node.get(last))
    return mutate


# (kind of key, edit, scenes whose cases rerun, rules of those cases, whether their packings rerun)
EDITS = [
    ("slope stage deck key", _edit("scenes.acceleration.duration_s", lambda v: v * 0.9), {"acceleration"}, LAMMPS, False),
    ("flat stage key", _edit("scenes.deceleration.v_stop", lambda v: v * 0.8), {"deceleration"}, LAMMPS, False),
    ("outputs key", _edit("scenes.acceleration.outputs.com_every_s", lambda v: v * 0.8), {"acceleration"}, LAMMPS,
     False),
    ("steady key", _edit("scenes.steady.steady_tol", lambda v: (v or 0.02) * 1.5), {"steady"}, LAMMPS, False),
    ("material key", _edit("material.mu_gg", lambda v: 0.45), {"deceleration", "acceleration", "steady"}, LAMMPS, True),
    ("analysis-only key", _edit("scenes.deceleration.description", lambda v: f"{v} (edited)"), {"deceleration"},
     ANALYSIS, False),
]


@pytest.fixture(scope="module")
def tiny_config() -> dict:
    config = yaml.safe_load(TINY.read_text())
    config.setdefault("material", {})
    return config


def test_unchanged_config_plans_nothing(tiny_run, tiny_config, tmp_path):
    assert planned(tiny_run, tiny_config, tmp_path) == set()


@pytest.mark.parametrize("kind, edit, scenes, rules, packings", EDITS, ids=[e[0] for e in EDITS])
def test_an_edit_plans_exactly_the_jobs_it_affects(tiny_run, tiny_config, tmp_path, kind, edit, scenes, rules,
                                                   packings):
    config = copy.deepcopy(tiny_config)
    edit(config)
    want = expected(config, scenes, rules, packings)
    assert want, f"{kind}: the tiny config has no case to check it on"
    got = planned(tiny_run, config, tmp_path)
    assert got == want, f"{kind}: planned but not affected {sorted(got - want)}; affected but not planned {sorted(want - got)}"


def test_a_fidelity_key_reruns_only_the_packings_and_cases_of_that_fidelity(tiny_run, tiny_config, tmp_path):
    config = copy.deepcopy(tiny_config)
    fidelity = config["scenes"]["deceleration"]["fidelity"]
    config["fidelities"][fidelity]["skin_d"] = 0.35
    scenes = {name for name, s in config["scenes"].items() if s.get("fidelity") == fidelity}
    want = expected(config, scenes, LAMMPS, packings=True)
    got = planned(tiny_run, config, tmp_path)
    assert got == want, f"planned but not affected {sorted(got - want)}; affected but not planned {sorted(want - got)}"


def test_a_d_sweep_adds_its_cases_and_only_the_packing_it_needs(tiny_run, tiny_config, tmp_path):
    """d named in the case folders; the material's d keeps (and reuses) today's packing."""
    config = copy.deepcopy(tiny_config)
    d = config["material"].get("d", 0.1)
    config["scenes"]["acceleration"]["d"] = [d, 0.9 * d]
    (fidelity,) = {config["scenes"]["acceleration"]["fidelity"]}
    got = planned(tiny_run, config, tmp_path)
    new = [c for c in cases_from_config(validate_config(config)) if c.scene == "acceleration"]
    assert sorted(c.name for c in new) == sorted([f"h12_d{d:g}", f"h12_d{0.9 * d:g}"])
    small = next(c for c in new if c.material["d"] != d)
    assert small.packing.endswith(f"_d{0.9 * d:g}")
    want = {f"{r}:acceleration/{c.name}" for c in new for r in LAMMPS} | FIGURES | {"all"}
    want |= {f"initial_packing:{fidelity}/{small.packing}", f"settle:{fidelity}/{small.packing}"}
    assert got == want, f"planned but not affected {sorted(got - want)}; affected but not planned {sorted(want - got)}"


def _other_fidelity(config, scene):
    return next(f for f in config["fidelities"] if f != config["scenes"][scene]["fidelity"])


def test_fidelity_by_h_reruns_that_thickness_with_its_own_packing_and_nothing_else(tiny_run, tiny_config, tmp_path):
    """acceleration shares its packing (tiny/h12_w16_s1) with deceleration: its 12 d cases moved to
    another fidelity settle their own packing under that fidelity and rerun; deceleration and steady do not."""
    config = copy.deepcopy(tiny_config)
    scene = config["scenes"]["acceleration"]
    (h,) = scene["h_d"]
    other = _other_fidelity(config, "acceleration")
    scene["fidelity_by_h"] = {h: other}
    want = expected(config, {"acceleration"}, LAMMPS, packings=True)
    assert {j for j in want if j.startswith("settle:")} == {f"settle:{other}/h12_w16_s1"}
    got = planned(tiny_run, config, tmp_path)
    assert got == want, f"planned but not affected {sorted(got - want)}; affected but not planned {sorted(want - got)}"


def test_fidelity_by_h_leaves_the_other_thicknesses_alone(tiny_run, tiny_config, tmp_path):
    """A second thickness at another fidelity: only its own (new) cases and packing are planned,
    the 12 d case keeps the scene's fidelity and its results; a key naming the scene's own fidelity plans nothing."""
    config = copy.deepcopy(tiny_config)
    scene = config["scenes"]["acceleration"]
    other = _other_fidelity(config, "acceleration")
    scene["h_d"] = scene["h_d"] + [18]
    scene["fidelity_by_h"] = {"18": other}
    got = planned(tiny_run, config, tmp_path)
    want = {f"{r}:acceleration/h18" for r in LAMMPS} | FIGURES | {"all"}
    want |= {f"initial_packing:{other}/h18_w16_s1", f"settle:{other}/h18_w16_s1"}
    assert got == want, f"planned but not affected {sorted(got - want)}; affected but not planned {sorted(want - got)}"

    config = copy.deepcopy(tiny_config)
    scene = config["scenes"]["acceleration"]
    scene["fidelity_by_h"] = {scene["h_d"][0]: scene["fidelity"]}
    assert planned(tiny_run, config, tmp_path) == set()
