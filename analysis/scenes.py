"""Scenes and cases: the configuration turned into one row per LAMMPS run.

A *scene* is a named group of cases in the config (``acceleration``,
``deceleration``, ``runout``, ``steady``, ...).  Its lists (``h_d``, ``theta``,
``H_com``, ``width_d``, ``seed``) are crossed into *cases*.  A case folder is
named by the thickness and by every other parameter the scene sweeps (a list
of more than one value), e.g. ``h48`` or ``h48_theta22_H2``: one case can be
asked for by path, ``results/<scene>/<case>/com.h5``.

The settled packing depends only on (fidelity, h, width, seed): it is made once
under ``results/packings/<fidelity>/h<h>_w<w>_s<seed>/`` and shared by every
angle and drop height.
"""
from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

SCHEMA = Path(__file__).resolve().parent.parent / "workflow" / "schemas" / "config.schema.yaml"

# Parameters crossed into cases, in the order they appear in case names.
SWEPT = ("h_d", "theta", "H_com", "width_d", "seed")
NAME_PREFIX = {"h_d": "h", "theta": "theta", "H_com": "H", "width_d": "w", "seed": "s"}


def _fmt(value: float) -> str:
    """Compact, path-safe number: 48 -> '48', 22.5 -> '22.5', 1e-3 -> '0.001'."""
    if float(value).is_integer():
        return str(int(value))
    return f"{value:g}"


@dataclass(frozen=True)
class Case:
    """One LAMMPS run: every parameter needed to render its deck (SI, degrees)."""

    scene: str
    name: str
    fidelity: str
    h_d: float
    theta: float
    H_com: float | None
    width_d: float
    seed: int
    stages: str  # "slope" or "slope+flat"
    slope_stop: str  # "distance" | "duration" | "steady"
    duration_s: float
    steady_tol: float
    steady_window_s: float
    flat_max_s: float
    v_stop: float
    outputs: dict = field(hash=False)
    material: dict = field(hash=False)
    numerics: dict = field(hash=False)

    @property
    def packing(self) -> str:
        """Name of the shared settled packing of this case."""
        return f"h{_fmt(self.h_d)}_w{_fmt(self.width_d)}_s{self.seed}"

    @property
    def has_flat(self) -> bool:
        return self.stages == "slope+flat"

    @property
    def slope_length(self) -> float | None:
        """Distance [m] the COM travels on the slope, H_com / sin(theta)."""
        if self.H_com is None:
            return None
        return self.H_com / math.sin(math.radians(self.theta))

    def packing_attributes(self) -> dict:
        """The parameters that decide the settled packing (shared across cases)."""
        out = {"fidelity": self.fidelity, "h_d": self.h_d, "width_d": self.width_d, "seed": self.seed}
        out.update({k: (v if v is not None else "none") for k, v in self.material.items()})
        out.update(self.numerics)
        return out

    def attributes(self) -> dict:
        """Every case parameter, flat, for HDF5 attributes (None -> "none")."""
        return {
            "scene": self.scene,
            "case": self.name,
            "theta": self.theta,
            "H_com": self.H_com if self.H_com is not None else "none",
            "stages": self.stages,
            "slope_stop": self.slope_stop,
            "duration_s": self.duration_s,
            **self.packing_attributes(),
        }


def load_config(path) -> dict:
    """Read a YAML config and validate it (defaults filled in) against the schema."""
    with open(path) as fh:
        config = yaml.safe_load(fh)
    return validate_config(config)


def validate_config(config: dict) -> dict:
    """Schema validation with defaults (snakemake's ``validate``), then semantics.

    The numerical stability of each fidelity is checked one layer down, by
    :func:`analysis.dem.stability.validate_config` (which calls this first).
    """
    from snakemake.utils import validate

    config = copy.deepcopy(config)
    validate(config, str(SCHEMA))
    cases_from_config(config)  # semantic checks raise ValueError naming the key
    return config


def _fidelity(config: dict, name: str, scene: str) -> dict:
    """Numerical settings of fidelity ``name``, schema defaults filled in."""
    from snakemake.utils import validate

    fidelities = config.get("fidelities", {})
    if name not in fidelities and name != "default":
        raise ValueError(
            f"scenes.{scene}.fidelity: '{name}' is not defined under 'fidelities' "
            f"(defined: {sorted(fidelities) or 'none'})"
        )
    settings = copy.deepcopy(fidelities.get(name, {}))
    wrapper = {"scenes": {"_": {"h_d": [1], "theta": [1]}}, "fidelities": {"_": settings}}
    validate(wrapper, str(SCHEMA))
    return wrapper["fidelities"]["_"]


def _check_scene(name: str, scene: dict) -> None:
    """Rules the JSON schema cannot express; messages name the offending key."""
    stop = scene["slope_stop"]
    if stop == "distance" and "H_com" not in scene:
        raise ValueError(f"scenes.{name}.slope_stop: 'distance' needs scenes.{name}.H_com (COM drop heights [m])")
    if scene["stages"] == "slope+flat" and stop != "distance":
        raise ValueError(
            f"scenes.{name}.stages: 'slope+flat' needs slope_stop: distance "
            f"(the flat stage starts when the COM has travelled H_com/sin(theta)), got '{stop}'"
        )
    if stop != "distance" and "H_com" in scene:
        raise ValueError(f"scenes.{name}.H_com: only used with slope_stop: distance, got slope_stop '{stop}'")
    if stop == "steady" and scene["steady_window_s"] * 3 > scene["duration_s"]:
        raise ValueError(
            f"scenes.{name}.duration_s: must be at least 3 steady windows "
            f"({3 * scene['steady_window_s']} s), got {scene['duration_s']} s"
        )
    out = scene["outputs"]
    for key in ("profiles_every_s", "dumps_every_s"):
        if out.get(key) is not None and out[key] < out["com_every_s"]:
            raise ValueError(f"scenes.{name}.outputs.{key}: must be >= com_every_s ({out['com_every_s']} s)")


def cases_from_config(config: dict) -> list[Case]:
    """All cases of all scenes, in config order.  Raises ValueError on bad input."""
    material = dict(config.get("material", {}))
    if material.get("damping") == "coeff_restitution" and material.get("restitution") is None:
        raise ValueError("material.restitution: needed (0 < e <= 1) when material.damping is 'coeff_restitution'")
    cases: list[Case] = []
    for scene_name, scene in config["scenes"].items():
        if not scene_name.replace("_", "").replace("-", "").isalnum():
            raise ValueError(f"scenes.{scene_name}: scene names may hold letters, digits, '_' and '-' only")
        _check_scene(scene_name, scene)
        numerics = _fidelity(config, scene["fidelity"], scene_name)
        lists = {key: list(scene.get(key, [None])) for key in SWEPT}
        for key, values in lists.items():
            if len(set(values)) != len(values):
                raise ValueError(f"scenes.{scene_name}.{key}: repeated values {values}")
        swept = [key for key in SWEPT if len(lists[key]) > 1]
        for combo in itertools.product(*(lists[key] for key in SWEPT)):
            p = dict(zip(SWEPT, combo))
            parts = [f"h{_fmt(p['h_d'])}"] + [f"{NAME_PREFIX[k]}{_fmt(p[k])}" for k in swept if k != "h_d"]
            cases.append(
                Case(
                    scene=scene_name,
                    name="_".join(parts),
                    fidelity=scene["fidelity"],
                    h_d=float(p["h_d"]),
                    theta=float(p["theta"]),
                    H_com=None if p["H_com"] is None else float(p["H_com"]),
                    width_d=float(p["width_d"]),
                    seed=int(p["seed"]),
                    stages=scene["stages"],
                    slope_stop=scene["slope_stop"],
                    duration_s=float(scene["duration_s"]),
                    steady_tol=float(scene["steady_tol"]),
                    steady_window_s=float(scene["steady_window_s"]),
                    flat_max_s=float(scene["flat_max_s"]),
                    v_stop=float(scene["v_stop"]),
                    outputs=dict(scene["outputs"]),
                    material=material,
                    numerics=dict(numerics),
                )
            )
    return cases


def packings_from_cases(cases: list[Case]) -> dict[tuple[str, str], Case]:
    """One representative case per shared packing, keyed by (fidelity, packing).

    Two scenes that use the same fidelity name must agree on its settings,
    otherwise their packings would silently differ.
    """
    out: dict[tuple[str, str], Case] = {}
    for case in cases:
        key = (case.fidelity, case.packing)
        if key in out and out[key].numerics != case.numerics:
            raise ValueError(f"fidelity '{case.fidelity}': scenes disagree on its settings")
        out.setdefault(key, case)
    return out
