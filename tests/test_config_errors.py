"""A broken config is refused before anything runs, every time, with the key named."""
import copy
import tomllib

import pytest
import yaml

from analysis.dem import budget, stability
from analysis.scenes import ConfigError

from snake_helpers import ROOT, run_snakemake

# Valid, cheap and self-contained (independent of the shipped configs).
BASE = {
    "fidelities": {"f": {"E": 1.31e9, "dt_factor": 10}},
    "scenes": {
        "slope": {"fidelity": "f", "h_d": [12], "theta": [24], "width_d": [16], "duration_s": 3,
                  "outputs": {"com_every_s": 0.05, "profiles_every_s": 0.1}},
        "flat": {"fidelity": "f", "stages": "slope+flat", "slope_stop": "distance", "h_d": [12], "theta": [24],
                 "H_com": [0.5], "width_d": [16], "duration_s": 10, "flat_max_s": 10},
    },
}


def _set(path: str, value):
    """A mutation setting ``path`` (dotted, as the error messages name keys) to ``value``."""
    def mutate(config):
        *parents, last = path.split(".")
        node = config
        for key in parents:
            node = node.setdefault(key, {})
        node[last] = value
    return mutate


def _expensive(config):
    config["fidelities"]["paper"] = {"E": 1.31e10, "dt_factor": 1}
    config["scenes"]["slope"].update(fidelity="paper", h_d=[96], width_d=[96], duration_s=20000)


def _unstable_for_12(config):
    config["fidelities"]["soft"] = {"E": 1.31e9, "dt_factor": 400}
    config["scenes"]["slope"]["fidelity_by_h"] = {12: "soft"}


# (what is broken, mutation, the key the message must name, validator)
BROKEN = [
    ("negative", _set("scenes.slope.h_d", [-12]), "scenes.slope.h_d[0]", stability.validate_runs),
    ("out of range", _set("scenes.flat.theta", [24, 75]), "scenes.flat.theta[1]", stability.validate_runs),
    ("misspelled key", _set("scenes.slope.thetta", [24]), "scenes.slope.thetta", stability.validate_runs),
    ("misspelled section", _set("fidelity", {}), "fidelity", stability.validate_runs),
    ("not a number", _set("scenes.flat.v_stop", "slow"), "scenes.flat.v_stop", stability.validate_runs),
    ("zero grain size", _set("material.d", 0), "material.d", stability.validate_runs),
    ("unknown fidelity", _set("scenes.slope.fidelity", "fats"), "scenes.slope.fidelity", stability.validate_runs),
    ("flat stage without a distance stop", _set("scenes.flat.slope_stop", "duration"), "scenes.flat.stages",
     stability.validate_runs),
    ("profiles finer than the COM series", _set("scenes.slope.outputs.profiles_every_s", 0.01),
     "scenes.slope.outputs.profiles_every_s", stability.validate_runs),
    ("box narrower than a few grains", _set("scenes.slope.width_d", [6]), "scenes.slope.width_d",
     stability.validate_runs),
    ("bins thicker than the layer", _set("scenes.slope.outputs.profile_bin_d", 13), "scenes.slope.outputs.profile_bin_d",
     stability.validate_runs),
    ("restitution model without e", _set("material.damping", "coeff_restitution"), "material.restitution",
     stability.validate_runs),
    ("unstable time step", _set("fidelities.f.dt_factor", 400), "dt_factor = 400", stability.validate_runs),
    ("fidelity of one thickness not defined", _set("scenes.slope.fidelity_by_h", {12: "fats"}),
     "scenes.slope.fidelity_by_h.12: 'fats' is not defined under 'fidelities'", stability.validate_runs),
    ("fidelity of a thickness the scene lacks", _set("scenes.slope.fidelity_by_h", {24: "f"}),
     "scenes.slope.fidelity_by_h: 24 is not a thickness of the scene (h_d: [12])", stability.validate_runs),
    ("fidelity keyed by a word", _set("scenes.slope.fidelity_by_h", {"thin": "f"}),
     "scenes.slope.fidelity_by_h.thin: not a number", stability.validate_runs),
    ("unstable fidelity of one thickness", _unstable_for_12, "scenes.slope (fidelity 'soft', h_d = 12)",
     stability.validate_runs),
    ("months of CPU", _expensive, "scenes.slope (case h96)", stability.validate_runs),
]


def test_the_base_config_is_valid():
    stability.validate_runs(copy.deepcopy(BASE))


@pytest.mark.parametrize("what, mutate, key, validator", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_config_is_refused_naming_the_key(what, mutate, key, validator):
    config = copy.deepcopy(BASE)
    mutate(config)
    with pytest.raises(ValueError) as err:
        validator(config)
    assert key in str(err.value), f"{what}: the message does not name {key!r}:\n{err.value}"
    # the complete check (what the workflow runs) refuses it too, with the same key
    with pytest.raises(ValueError) as err:
        stability.validate_runs(config)
    assert key in str(err.value)


@pytest.mark.parametrize("by_h, refused", [({}, True), ({12: "fine"}, True), ({48: "fine"}, False)],
                         ids=["scene fidelity", "the other thickness finer", "the thick layer finer"])
def test_the_stability_check_sees_each_thickness_at_its_own_fidelity(by_h, refused):
    """dt_factor 40 at E = 1.31e9 Pa is stable for 12 d, not for 48 d (analysis/dem/data/stability_map.json):
    the scene is refused unless its 48 d cases run at a finer fidelity (fidelity_by_h)."""
    config = copy.deepcopy(BASE)
    config["fidelities"] = {"coarse": {"E": 1.31e9, "dt_factor": 40}, "fine": {"E": 1.31e9, "dt_factor": 10}}
    config["scenes"] = {"slope": {**BASE["scenes"]["slope"], "fidelity": "coarse", "h_d": [12, 48],
                                  "fidelity_by_h": by_h}}
    if refused:
        with pytest.raises(ConfigError, match=r"scenes\.slope \(fidelity 'coarse', h_d = 48\): dt_factor = 40"):
            stability.validate_runs(config)
    else:
        stability.validate_runs(config)


def test_the_cost_refusal_gives_the_predicted_time_and_the_keys_that_drive_it():
    config = copy.deepcopy(BASE)
    _expensive(config)
    with pytest.raises(ConfigError) as err:
        stability.validate_runs(config)
    text = str(err.value)
    for word in ("CPU-days", "h_d = 96", "width_d = 96", "duration_s = 20000 s", "dt_factor = 1", "allow_expensive"):
        assert word in text, word


def test_allow_expensive_runs_it_with_a_warning(capsys):
    config = copy.deepcopy(BASE)
    _expensive(config)
    config["allow_expensive"] = True
    with pytest.warns(UserWarning, match="CPU-days"):
        stability.validate_runs(config)
    assert "WARNING (allow_expensive: true)" in capsys.readouterr().err


def test_shipped_configs_are_within_the_budget():
    from analysis.scenes import cases_from_config, load_config

    for name in ("config.yaml", "paper.yaml"):
        config = load_config(ROOT / "config" / name)
        assert budget.check_budget(config, cases_from_config(config)) == [], name


@pytest.mark.workflow
def test_snakemake_refuses_it_before_anything_runs(tmp_path):
    config = copy.deepcopy(BASE)
    _expensive(config)
    path = tmp_path / "expensive.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = run_snakemake(tmp_path, "--configfile", str(path), "-n", check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "scenes.slope (case h96)" in text and "CPU-days" in text and "allow_expensive" in text
    assert not (tmp_path / "results").exists()


def test_conda_env_lists_the_project_dependencies_and_installs_the_project():
    """`--use-conda`: the env holds pyproject's dependencies (snakemake aside: a job imports the
    snakemake that runs the workflow) and its post-deploy script installs the project itself."""
    env = yaml.safe_load((ROOT / "workflow" / "envs" / "longrunout.yaml").read_text())
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert sorted(pip) == sorted(d for d in project if not d.startswith("snakemake"))
    deploy = (ROOT / "workflow" / "envs" / "longrunout.post-deploy.sh").read_text()
    assert 'pip install --no-deps -e "$LONGRUNOUT_ROOT"' in deploy
    assert "os.environ.update(LONGRUNOUT_ROOT=str(workflow.basedir))" in (ROOT / "workflow/rules/common.smk").read_text()


@pytest.mark.workflow
def test_snakemake_checks_the_stability_of_every_swept_grain_size(tmp_path):
    """Larger grains load the layer more (rho_p g h d / E): the second d of a sweep is checked too."""
    config = {"fidelities": {"f": {"E": 1.31e9, "dt_factor": 30}},
              "scenes": {"s": {"fidelity": "f", "h_d": [24], "theta": [20], "d": [0.05, 0.5], "width_d": [16]}}}
    path = tmp_path / "sizes.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = run_snakemake(tmp_path, "--configfile", str(path), "-n", check=False)
    assert proc.returncode != 0
    assert "scenes.s (fidelity 'f', h_d = 24, d = 0.5)" in proc.stdout + proc.stderr and "too soft" in proc.stdout + proc.stderr
    config["scenes"]["s"]["d"] = [0.05]
    path.write_text(yaml.safe_dump(config))
    run_snakemake(tmp_path, "--configfile", str(path), "-n")
