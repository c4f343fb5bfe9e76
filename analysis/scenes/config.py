"""Loading and checking a whole config: every scene kind's rules after the schema's."""
from __future__ import annotations

import copy

import yaml

from analysis.scenes.collapse import collapse_cases_from_config
from analysis.scenes.errors import ConfigError
from analysis.scenes.incline import cases_from_config
from analysis.scenes.schema import _describe, _Loader, _validator, coerce_numbers, normalise_keys
from analysis.scenes.shear import shear_cases_from_config
from analysis.scenes.slide import slide_cases_from_config
from analysis.scenes.threshold import threshold_cases_from_config


def load_config(*paths) -> dict:
    """Read YAML config(s) and validate them (defaults filled in) against the schema.

    Several paths are merged in order before validation, as Snakemake merges several
    ``--configfile`` (an overlay such as config/paper_full.yaml need not be valid alone).
    """
    from snakemake.utils import update_config

    config: dict = {}
    for path in paths:
        with open(path) as fh:
            update_config(config, yaml.load(fh, Loader=_Loader) or {})  # noqa: S506 (a SafeLoader)
    return validate_config(config)


def validate_config(config: dict) -> dict:
    """A checked copy of ``config``, defaults filled in (:func:`check_config`).

    The numerical stability of each case's fidelity is checked one layer down, by
    :func:`analysis.dem.stability.validate_runs` (which calls this first).
    """
    config = copy.deepcopy(config)
    check_config(config)
    return config


def check_config(config: dict) -> dict:
    """Check ``config`` in place (snakemake's ``config``); raise :class:`ConfigError` naming the key.

    1. strings that read as numbers where the schema wants a number become numbers
       (``E: 1.31e10`` is a string to PyYAML and to snakemake's config loader), and the
       thicknesses keying ``scenes.<s>.fidelity_by_h`` canonical strings (:func:`normalise_keys`);
    2. the JSON schema, defaults filled in; every error is given as ``key.path: problem``,
       unknown keys with the nearest known one;
    3. the rules the schema cannot express (:func:`cases_from_config`).
    """
    if not isinstance(config, dict):
        raise ConfigError(f"config: expected a mapping of keys (material, fidelities, scenes, ...), got {config!r}")
    coerce_numbers(config)
    normalise_keys(config)
    problems: list[str] = []
    for error in sorted(_validator().iter_errors(config), key=lambda e: [str(p) for p in e.absolute_path]):
        problems += [line for line in _describe(error) if line not in problems]
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else
                          f"{len(problems)} problems in the config:\n  - " + "\n  - ".join(problems))
    cases_from_config(config)  # semantic checks raise ConfigError naming the key
    collapse_cases_from_config(config)  # the column-collapse scenes (config key collapse)
    shear_cases_from_config(config)  # the plane-shear scenes (config key shear)
    threshold_cases_from_config(config)  # the flow-threshold scenes (config key threshold)
    slide_cases_from_config(config)  # the finite-slide scenes (config key slide)
    check_calibration(config)  # the calibration the theory uses (config key calibration)
    return config


def check_calibration(config: dict) -> None:
    """``calibration.shear_rheology`` must exist when the theory of steady scenes is calibrated from plane shear."""
    from pathlib import Path

    from analysis.scenes.schema import SCHEMA

    cal = config.get("calibration") or {}
    if cal.get("source", "shear") != "shear" or "steady" not in (config.get("scenes") or {}):
        return
    path = Path(cal.get("shear_rheology", "docs/plane_shear/rheology.json"))
    root = SCHEMA.parents[2]
    if not (path if path.is_absolute() else root / path).is_file():
        raise ConfigError(f"calibration.shear_rheology: {path} does not exist (the plane-shear calibration: "
                          "`snakemake shear_docs --configfile config/shear.yaml`), or set calibration.source: incline")
