"""The stress bookkeeping of the plane-shear cell, checked (a diagnostic of docs/plane_shear.md, "Plane
shear against the incline"):

    python -m analysis.science.calibration.shear_stress CONFIG SCENE CASE [CASE ...] --out PREFIX

For each case the plane-shear deck is rendered as the workflow renders it (``analysis.dem.shear``), run
to its steady stop and on for ``lammps_inputs/shear_stress_check.lmp`` (a few more strains with the
stress parts and the grains written every tenth of a strain), under ``nice -n 10`` in a temporary
folder; the table ``PREFIX.{csv,md}`` holds, over those frames (mean ± standard error over frames):

* ``mu_xy`` = tau / p_yy of the deck (tau = -p_xy, LAMMPS's symmetric tensor stores sum dx f_y);
* ``asym`` = (W_yx - W_xy) / (A p_yy) = sum of the torques on the grains / (A p_yy): mu_yx = mu_xy - asym
  is the friction of the other shear component (the shear stress on planes of constant y);
  ``asym_exact``: the same from the change of the grains' spin over the frames (sum I dω/dt, exact);
* ``kinetic_yy``, ``kinetic_xy``: the kinetic parts' shares of p_yy and tau (temp/deform: velocities
  relative to the streaming profile of the cell);
* ``kinetic_xx_drift``: the part of the kinetic p_xx from a uniform x drift of the cell relative to
  that streaming profile (sum m Δv² / A over p_yy, Δv = the grains' mean x velocity relative to it),
  the recomputed kinetic stress against LAMMPS's (``kinetic_check``, 1 when they agree).
"""
from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from analysis.dem.shear import DATA, DECK, read_triclinic_dump, render_shear, shear_values
from analysis.dem.templates import render
from analysis.science.tables import write_table

PARTIAL = "shear_stress_check.lmp"
CHECK_STRAINS = 4
FRAMES_PER_STRAIN = 10


def _case(config_path, scene: str, name: str):
    from analysis.scenes.config import check_config, load_config
    from analysis.scenes.shear import shear_cases_from_config

    cases = {(c.scene, c.name): c for c in shear_cases_from_config(check_config(load_config(config_path)))}
    if (scene, name) not in cases:
        raise ValueError(f"{config_path}: no shear case {scene}/{name}")
    return cases[(scene, name)]


def check_deck(case) -> str:
    """The case's rendered in.shear.lmp with the check appended after its steady stop."""
    values = shear_values(case)
    every = max(1, values["block"] // FRAMES_PER_STRAIN)
    extra = render(PARTIAL, {"block": values["block"], "check_every": every, "check_strains": CHECK_STRAINS})
    return render(DECK, values) + extra


def run(case, run_dir) -> Path:
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    render_shear(case, run_dir / DATA, run_dir / DECK)
    (run_dir / DECK).write_text(check_deck(case))
    lmp = shutil.which("lmp") or str(Path(sys.executable).parent / "lmp")
    done = subprocess.run(["nice", "-n", "10", lmp, "-in", DECK, "-log", "log.lammps", "-echo", "none"],
                          cwd=run_dir, stdout=subprocess.DEVNULL)
    if done.returncode != 0:
        raise RuntimeError(f"shear case {case.scene}/{case.name}: LAMMPS exit code {done.returncode}")
    return run_dir


def _thermo(log_path) -> dict[int, dict]:
    """The thermo rows of the check (the block whose header names c_check_virial[4]), by step."""
    rows, header = {}, None
    for line in Path(log_path).read_text().splitlines():
        fields = line.split()
        if fields[:1] == ["Step"] and "c_check_virial[4]" in fields:
            header = fields
        elif header and len(fields) == len(header) and fields[0].isdigit():
            rows[int(fields[0])] = dict(zip(header, map(float, fields)))
        elif line.startswith("Loop time"):
            header = None
    return rows


def reduce(case, run_dir) -> dict:
    """One row of the table (module docstring) from a finished check run."""
    run_dir = Path(run_dir)
    thermo = _thermo(run_dir / "log.lammps")
    frames = [f for f in _atom_frames(run_dir / "check_atoms.dump") if f["step"] in thermo]
    if len(frames) < 3:
        raise ValueError(f"{run_dir}: {len(frames)} frames of the check, expected about {CHECK_STRAINS * FRAMES_PER_STRAIN}")
    out = {k: [] for k in ("mu", "asym", "k_yy", "k_xy", "drift", "k_check", "p_yy")}
    for f in frames:
        t = thermo[f["step"]]
        area = t["Lx"] * t["Ly"]
        a = f["atoms"]
        y, vx, m, tq = a["y"], a["vx"], a["mass"], a["tqz"]
        p_yy, tau = t["c_stress[2]"], -t["c_stress[4]"]
        # temp/deform's streaming profile: the velocity jump across the cell, zero at its bottom
        v_stream = t["v_gdot"] * (y - t["Ylo"])
        dv = vx - v_stream
        drift = float(np.sum(m * dv) / np.sum(m))
        out["mu"].append(tau / p_yy)
        out["asym"].append(float(np.sum(tq)) / area / p_yy)
        out["k_yy"].append(t["c_check_ke[2]"] / p_yy)
        out["k_xy"].append(-t["c_check_ke[4]"] / tau)
        out["drift"].append(float(np.sum(m) * drift ** 2) / area / p_yy)
        out["k_check"].append(float(np.sum(m * dv * dv)) / area / t["c_check_ke[1]"])
        out["p_yy"].append(p_yy)
    # exact: sum of torques = d/dt sum I omega (disks: I = m r^2 / 2), over the frames' span
    first, last = frames[0], frames[-1]
    span = thermo[last["step"]]["Time"] - thermo[first["step"]]["Time"]
    spin = [float(np.sum(0.5 * f["atoms"]["mass"] * f["atoms"]["radius"] ** 2 * f["atoms"]["omegaz"])) for f in (first, last)]
    t0 = thermo[first["step"]]
    row = {"scene": case.scene, "case": case.name, "I_target": case.I_target, "pressure": case.pressure,
           "frames": len(frames)}
    for key, name in (("mu", "mu_xy"), ("asym", "asym"), ("k_yy", "kinetic_yy"), ("k_xy", "kinetic_xy"),
                      ("drift", "kinetic_xx_drift"), ("k_check", "kinetic_check")):
        x = np.array(out[key])
        row[name] = float(x.mean())
        row[f"{name}_sem"] = float(x.std(ddof=1) / math.sqrt(x.size))
    row["asym_exact"] = (spin[1] - spin[0]) / span / (t0["Lx"] * t0["Ly"]) / float(np.mean(out["p_yy"]))
    return row


def _atom_frames(path) -> list[dict]:
    frames = []
    for f in read_triclinic_dump(path):
        frames.append({"step": int(f["step"]),
                       "atoms": {c: f[c] for c in ("y", "vx", "vy", "mass", "radius", "tqz", "omegaz")}})
    return frames


NOTES = ["The stress bookkeeping of the plane-shear cell, after its steady stop (written by "
         "`python -m analysis.science.calibration.shear_stress`; mean ± standard error over frames a tenth "
         "of a strain apart, 4 strains per run). mu_xy: tau / p_yy of the deck; asym: (W_yx - W_xy) / (A p_yy) "
         "from the torques on the grains (mu_yx = mu_xy - asym), asym_exact: the same from the change of the "
         "grains' spin; kinetic_yy, kinetic_xy: kinetic shares of p_yy and tau; kinetic_xx_drift: the cell's "
         "uniform x drift in the kinetic p_xx, over p_yy."]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("scene")
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--out", required=True, help="table prefix: PREFIX.csv and PREFIX.md")
    args = ap.parse_args(argv)
    rows = []
    for name in args.cases:
        case = _case(args.config, args.scene, name)
        with tempfile.TemporaryDirectory(prefix="shear_stress_") as tmp:
            rows.append(reduce(case, run(case, tmp)))
        print(rows[-1])
    out = Path(args.out)
    write_table(rows, csv_path=out.with_suffix(".csv"), md_path=out.with_suffix(".md"), notes=NOTES,
                floatfmt="{:.5g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
