"""The stress tensor inside a steady incline flow, measured as plane shear measures it (a diagnostic of
docs/plane_shear.md, "Plane shear against the incline").

The incline calibration takes the stresses from the weight (N = g cos(theta) int rho, tau = N tan(theta),
exact in a steady periodic flow) and plane shear takes them from LAMMPS's virial (``compute pressure``).
This module runs one steady incline case of a config with LAMMPS's per-atom stress summed per depth bin
(``lammps_inputs/stress_profiles.lmp``, included after the profile fix of the case's own rendered
``in.flow.lmp``) and compares, bin by bin over the final steady window:

* the virial stress with the weight: sigma_yy / N and (tau / sigma_yy) / tan(theta) (both 1 if the
  stress bookkeeping plane shear relies on is right);
* sigma_xx / sigma_yy (normal-stress difference) and the kinetic share of sigma_yy, against the
  plane-shear cell;
* the local I (the calibration's own: ``measure.measure_case``) and the solid fraction.

    python -m analysis.science.calibration.incline_stress run CONFIG SCENE CASE RUN_DIR   # LAMMPS
    python -m analysis.science.calibration.incline_stress reduce CONFIG SCENE CASE RUN_DIR CSV

``run`` needs the case's settled packing (``results/packings/<fidelity>/<packing>/``, the workflow's
``settle`` rule); ``reduce`` writes one row per depth bin (units in the column names' docstring below)
and prints the bulk means.
"""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from analysis.dem import decks
from analysis.dem.lammps_output import marker, read_ave_chunk, read_log
from analysis.science.calibration import measure

ROOT = Path(__file__).resolve().parents[3]
ANCHOR = "profiles.txt format"
# the value columns of stress.txt, in order (read by position, after Chunk, Coord1, Ncount)
STRESS_COLUMNS = ("s_xx", "s_yy", "s_xy", "k_xx", "k_yy", "k_xy")


def _case(config_path, scene: str, name: str):
    from analysis.scenes.config import check_config, load_config
    from analysis.scenes.incline import cases_from_config

    cases = {(c.scene, c.name): c for c in cases_from_config(check_config(load_config(config_path)))}
    if (scene, name) not in cases:
        raise ValueError(f"{config_path}: no case {scene}/{name} (known: {sorted(cases)})")
    case = cases[(scene, name)]
    if case.slope_stop != "steady" or case.outputs.get("profiles_average") != "window":
        raise ValueError(f"case {scene}/{name}: needs slope_stop: steady and outputs.profiles_average: window "
                         "(stress profiles are averaged over the blocks of the steady window)")
    return case


def stress_deck(case, layer_json) -> str:
    """The case's rendered flow deck with the stress partial included after its profile fix."""
    layer = json.loads(Path(layer_json).read_text())
    values = decks.flow_values(case, layer["y_surface"])
    deck = decks.render("in.flow.lmp", values)
    partial = decks.render("stress_profiles.lmp", values)
    lines = deck.splitlines(keepends=True)
    at = [i for i, line in enumerate(lines) if ANCHOR in line]
    if len(at) != 1:
        raise ValueError(f"in.flow.lmp: expected one line with {ANCHOR!r} (the profile fix), found {len(at)}")
    return "".join(lines[: at[0] + 1]) + partial + "".join(lines[at[0] + 1:])


def run(config_path, scene: str, name: str, run_dir) -> Path:
    """Render and run the stress deck of one case in ``run_dir`` (LAMMPS under nice, one rank)."""
    case = _case(config_path, scene, name)
    packing = ROOT / "results" / "packings" / case.fidelity / case.packing
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "in.flow.lmp").write_text(stress_deck(case, packing / "layer.json"))
    shutil.copy(packing / "layer.json", run_dir / "layer.json")
    shutil.copy(packing / "settled.restart", run_dir / "settled.restart")
    lmp = shutil.which("lmp") or str(Path(sys.executable).parent / "lmp")
    done = subprocess.run(["nice", "-n", "10", lmp, "-in", "in.flow.lmp", "-log", "log.lammps", "-echo", "none"],
                          cwd=run_dir, stdout=subprocess.DEVNULL)
    if done.returncode != 0:
        raise RuntimeError(f"case {scene}/{name}: LAMMPS exit code {done.returncode} (see {run_dir / 'log.lammps'})")
    return run_dir


def _steady_marker(log_path) -> dict:
    try:
        return marker(read_log(log_path), "steady")
    except KeyError:
        raise ValueError(f"{log_path}: no LONGRUNOUT steady line: the run did not reach its steady stop") from None


def bin_rows(case, run_dir) -> tuple[list[dict], dict]:
    """Per depth bin over the final steady window: the calibration's measurement and the virial stress."""
    run_dir = Path(run_dir)
    layer = json.loads((run_dir / "layer.json").read_text())
    values = decks.flow_values(case, layer["y_surface"])
    mark = _steady_marker(run_dir / "log.lammps")
    stop = int(mark["step"])
    window = values["steady_window"]
    steps, names, prof = read_ave_chunk(run_dir / "profiles.txt")
    s_steps, s_names, stress = read_ave_chunk(run_dir / "stress.txt")
    if not np.array_equal(steps, s_steps):
        raise ValueError(f"{run_dir}: profiles.txt and stress.txt hold different blocks")
    keep = (steps <= stop) & (steps > stop - window)
    if int(keep.sum()) != case.steady_blocks:
        raise ValueError(f"{run_dir}: {int(keep.sum())} blocks in the steady window, expected {case.steady_blocks}")
    col = {n: i for i, n in enumerate(names)}
    if len(s_names) != 3 + len(STRESS_COLUMNS):
        raise ValueError(f"{run_dir}/stress.txt: columns {s_names}, expected Chunk, Coord1, Ncount and {len(STRESS_COLUMNS)} stresses")
    scol = {n: 3 + i for i, n in enumerate(STRESS_COLUMNS)}
    z = prof[0, :, col["Coord1"]]
    y = layer["y_surface"] - z
    order = np.argsort(y)
    count = prof[keep][:, :, col["Ncount"]]
    mass = prof[keep][:, :, col["mass"]]
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = np.where(count > 0, prof[keep][:, :, col["v_mvx"]] / np.where(mass > 0, mass, 1.0), 0.0)
    mat = case.material
    solid = prof[keep][:, :, col["density/mass"]] / mat["rho_p"]
    dt = values["dt"]
    profiles = {"y": y[order], "vx": vx[:, order], "solid_fraction": solid[:, order], "time": steps[keep] * dt}
    com = np.loadtxt(run_dir / "com.txt", comments="#")
    attrs = {"theta": case.theta, "h": layer["h"], "d": mat["d"], "rho_p": mat["rho_p"], "g": mat["g"],
             "bin_height": values["bin_height"], "average": "window", "case": case.name, "h_d": case.h_d}
    com_attrs = {"steady_window_start": (stop - window) * dt}
    c = measure.measure_case({"time": com[:, 1], "v_com": com[:, 3]}, profiles, attrs, com_attrs=com_attrs)
    area = case.width_d * mat["d"] * values["bin_height"]
    S = {k: stress[keep][:, :, scol[k]].mean(axis=0)[order] for k in STRESS_COLUMNS}
    sxx, syy = -S["s_xx"] / area, -S["s_yy"] / area
    tau = S["s_xy"] / area  # tau = -p_xy = +sum(S_xy) / area (x downslope, y away from the base)
    kyy = -S["k_yy"] / area
    tan_t = math.tan(math.radians(case.theta))
    rows = []
    for i in range(y.size):
        with np.errstate(invalid="ignore", divide="ignore"):
            rows.append({
                "depth_d": float(c.y[i] / mat["d"]), "bulk": bool(c.bulk[i]), "nu": float(c.nu[i]),
                "vx_m_s": float(c.v[i]), "I": float(c.I[i]), "N_weight_Pa": float(c.N[i]),
                "sigma_yy_Pa": float(syy[i]), "sigma_xx_Pa": float(sxx[i]), "tau_Pa": float(tau[i]),
                "sigma_yy_over_N": float(syy[i] / c.N[i]), "mu_virial": float(tau[i] / syy[i]),
                "mu_virial_over_tan": float(tau[i] / syy[i] / tan_t), "sxx_over_syy": float(sxx[i] / syy[i]),
                "kinetic_share_yy": float(kyy[i] / syy[i]),
                "I_virial": float(c.gamma_dot[i] * mat["d"] / math.sqrt(syy[i] / mat["rho_p"])) if syy[i] > 0 else float("nan"),
            })
    b = c.bulk
    wsum = float(np.sum(syy[b]))
    summary = {"case": f"{case.scene}/{case.name}", "theta": case.theta, "h_d": case.h_d, "width_d": case.width_d,
               "window_s": window * dt, "stop_time_s": stop * dt, "v_com": c.v_com_final, "I_mean": c.I_mean,
               "I_err": c.I_err, "nu_mean": c.nu_mean, "I_bulk_min": float(np.nanmin(c.I[b])),
               "I_bulk_max": float(np.nanmax(c.I[b])), "n_bulk_bins": int(b.sum()),
               "sigma_yy_over_N_bulk": wsum / float(np.sum(c.N[b])),
               "mu_virial_bulk": float(np.sum(tau[b])) / wsum,
               "mu_virial_over_tan_bulk": float(np.sum(tau[b])) / wsum / tan_t,
               "sxx_over_syy_bulk": float(np.sum(sxx[b])) / wsum, "kinetic_share_yy_bulk": float(np.sum(kyy[b])) / wsum}
    # the least-sheared bulk depth and the two ends of the bulk (the shape of I(y) at uniform mu)
    idx = np.nonzero(b)[0]
    i_min = int(idx[np.nanargmin(c.I[idx])])
    for tag, i in (("I_min", i_min), ("top", int(idx[0])), ("bottom", int(idx[-1]))):
        summary.update({f"{tag}_depth_d": rows[i]["depth_d"], f"{tag}_I": rows[i]["I"], f"{tag}_nu": rows[i]["nu"],
                        f"{tag}_kinetic_share_yy": rows[i]["kinetic_share_yy"], f"{tag}_N_Pa": rows[i]["N_weight_Pa"]})
    return rows, summary


def reduce(config_path, scene: str, name: str, run_dir, csv_out) -> dict:
    """Per-bin table (CSV) of one run; returns the bulk summary."""
    from analysis.science.tables import write_table

    rows, summary = bin_rows(_case(config_path, scene, name), run_dir)
    write_table(rows, csv_path=csv_out, floatfmt="{:.6g}")
    Path(csv_out).with_suffix(".json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) == 5 and argv[0] == "run":
        run(*argv[1:])
        return 0
    if len(argv) == 6 and argv[0] == "reduce":
        print(json.dumps(reduce(*argv[1:]), indent=1))
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
