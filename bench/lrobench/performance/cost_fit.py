"""What a LAMMPS run costs: every settle and flow run of the suite, and the fitted cost model.

``scaling.csv``: one row per LAMMPS run of the performance studies (the scaling
grid of thicknesses x widths, and the pareto runs, which vary the time step and
the pair style from one packing).  ``cost_model.json``: the fit, read at import
by :mod:`analysis.dem.cost`:

    atoms     = per_d2 h_d W_d + per_d_width W_d
    cpu_flow  = (c0 + c1 dt) atoms steps f_pair_style + overhead_s        [s, one core]
    settle_s  = (s0 + s_per_d2 h_d^2) (E / E_ref)^E_exponent               [s of simulated time]
    S         = 1 + build_cost builds_per_surface_step u_s dt / (skin_d d)  (speed factor, timing.csv)

The dt term is the neighbour-list rebuilds (grains cross the skin in fewer steps
when dt is larger).  c0, c1, the pair-style factor and the overhead are fitted
together by least squares on log(measured / predicted), the settle duration the
same way, atoms by linear least squares.  :func:`fit` is deterministic, so a test can refit
the tracked ``scaling.csv`` and compare with the tracked JSON.
"""
from __future__ import annotations

import json

import numpy as np

from lrobench.tables import machine, num, read_csv, write_csv, write_json

COLUMNS = ["study", "stage", "fidelity", "packing_fidelity", "packing", "E", "dt_factor", "dt_s", "pair_style",
           "h_d", "width_d", "seed", "atoms", "steps", "sim_s", "cpu_s", "loop_s", "wall_s", "max_overlap_d",
           "date", "machine", "lammps"]
SCALE = {"c0": 1e-7, "c1": 1e-4}  # typical sizes, so that the fitted numbers are of order one
E_REF = 1.31e10  # [Pa] the paper's stiffness: the settle duration is written relative to it


def run_rows(records) -> list[dict]:
    """Rows of scaling.csv from run_group records: each packing's settle once, then each flow."""
    rows, seen = [], set()
    for path in records:
        rec = json.loads(open(path).read())
        s = rec["settle"]
        if (s["fidelity"], s["packing"]) not in seen:
            seen.add((s["fidelity"], s["packing"]))
            rows.append({**s, "study": rec["study"], "packing_fidelity": s["fidelity"], "machine": machine(),
                         "lammps": s["lammps_version"]})
        for r in rec["flows"]:
            rows.append({**r, "study": rec["study"], "packing_fidelity": s["fidelity"], "machine": machine(),
                         "lammps": r["lammps_version"]})
    return rows


def _as_float(rows: list[dict], key: str) -> np.ndarray:
    return np.array([num(r[key]) if isinstance(r[key], str) else float(r[key]) for r in rows])


def fit(rows: list[dict], ranks_rows: list[dict] | None = None) -> dict:
    """The cost model from scaling.csv rows (dicts of strings or numbers)."""
    from scipy.optimize import least_squares

    flow = [r for r in rows if r["stage"] == "flow"]
    settle = [r for r in rows if r["stage"] == "settle"]
    if len(flow) < 4:
        raise ValueError(f"cost model: needs at least 4 flow runs, got {len(flow)}")
    h, w, atoms = (_as_float(flow, k) for k in ("h_d", "width_d", "atoms"))
    (per_d2, per_w), *_ = np.linalg.lstsq(np.column_stack([h * w, w]), atoms, rcond=None)

    dt, steps, cpu = (_as_float(flow, k) for k in ("dt_s", "steps", "cpu_s"))
    styles = sorted({r["pair_style"] for r in flow} - {"granular"})
    is_style = {s: np.array([r["pair_style"] == s for r in flow]) for s in styles}
    vary_dt = len(set(dt.round(12))) > 1

    def predict(p, dt_, atoms_, steps_, masks):
        c0, c1, overhead = p[0] * SCALE["c0"], (p[1] * SCALE["c1"] if vary_dt else 0.0), p[2]
        factor = np.ones_like(dt_)
        for i, s in enumerate(styles):
            factor = np.where(masks[s], p[3 + i], factor)
        return (c0 + c1 * dt_) * atoms_ * steps_ * factor + overhead

    def residuals(p):
        return np.log(predict(p, dt, atoms, steps, is_style) / cpu)

    x0 = np.array([1.0, 1.0, 0.5] + [0.6] * len(styles))
    lower = np.array([1e-3, 0.0, 0.0] + [0.05] * len(styles))
    upper = np.array([1e3, 1e3, 30.0] + [5.0] * len(styles))
    sol = least_squares(residuals, x0, bounds=(lower, upper), method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    p = sol.x
    ratio_flow = cpu / predict(p, dt, atoms, steps, is_style)

    out = {
        "description": "CPU cost model of LAMMPS runs (analysis.dem.cost), fitted to results/scaling.csv "
                       "by bench/lrobench/performance/cost_fit.py",
        "atoms": {"per_d2": float(per_d2), "per_d_width": float(per_w)},
        "flow": {"cpu_per_atom_step_s": float(p[0] * SCALE["c0"]),
                 "cpu_per_atom_step_per_dt": float(p[1] * SCALE["c1"]) if vary_dt else 0.0,
                 "overhead_s": float(p[2]),
                 "pair_style_factor": {"granular": 1.0, **{s: float(p[3 + i]) for i, s in enumerate(styles)}}},
        "quality": {"n_flow_runs": len(flow), "flow_measured_over_predicted": [float(ratio_flow.min()),
                                                                                float(ratio_flow.max())],
                    "dt_factors": sorted({float(num(r["dt_factor"]) if isinstance(r["dt_factor"], str)
                                                else r["dt_factor"]) for r in flow}),
                    "atoms_range": [int(atoms.min()), int(atoms.max())]},
    }
    if len(settle) >= 2:
        hs, sim, Es = _as_float(settle, "h_d"), _as_float(settle, "sim_s"), _as_float(settle, "E")
        vary_E = len(set(Es)) > 1

        def settle_s(q, h_, E_):
            return (q[0] + q[1] * 1e-3 * h_**2) * ((E_ / E_REF) ** q[2] if vary_E else 1.0)

        fit_s = least_squares(lambda q: np.log(settle_s(q, hs, Es) / sim), np.array([1.0, 1.0, 0.0]),
                              bounds=([1e-3, 0.0, -2.0], [100.0, 1e3, 2.0]), method="trf", xtol=1e-12,
                              ftol=1e-12, gtol=1e-12)
        s0, s2, s_exp = fit_s.x[0], fit_s.x[1] * 1e-3, (fit_s.x[2] if vary_E else 0.0)
        ratio_sim = sim / settle_s(fit_s.x, hs, Es)
        masks = {s: np.array([r["pair_style"] == s for r in settle]) for s in styles}
        pred = predict(p, _as_float(settle, "dt_s"), _as_float(settle, "atoms"), _as_float(settle, "steps"), masks)
        ratio_settle = _as_float(settle, "cpu_s") / pred
        out["settle"] = {"s0": float(s0), "s_per_d2": float(s2), "E_ref": E_REF, "E_exponent": float(s_exp)}
        out["quality"].update(n_settle_runs=len(settle),
                              settle_measured_over_predicted=[float(ratio_settle.min()), float(ratio_settle.max())],
                              settle_sim_s_range=[float(sim.min()), float(sim.max())],
                              settle_duration_measured_over_predicted=[float(ratio_sim.min()),
                                                                       float(ratio_sim.max())])
    else:
        raise ValueError(f"cost model: needs at least 2 settle runs, got {len(settle)}")
    out["mpi_efficiency"] = None
    out["mpi_source"] = "not measured: the ranks study did not run (skipped, e.g. by bench/config/one_process.yaml)"
    if ranks_rows:
        one = next(r for r in ranks_rows if int(r["ranks"]) == 1 and int(r["jobs"]) == 1)
        two = next(r for r in ranks_rows if int(r["ranks"]) == 2)
        speedup = num(one["wall_s"]) / num(two["wall_s"])
        out["mpi_efficiency"] = speedup / 2.0
        out["mpi_source"] = f"results/ranks.csv: 2 ranks ran {speedup:.2f}x faster than 1 (wall time)"
    dates = sorted(str(r["date"]) for r in rows)
    out["measured"] = {"first": dates[0], "last": dates[-1], "machine": str(rows[0]["machine"]),
                       "lammps": str(rows[0]["lammps"])}
    return out


def fit_speed(rows: list[dict]) -> dict:
    """The speed factor S of the cost model from the timing study's windows (timing.csv rows).

    Per (h_d, skin_d): the windows at rest give the slow layer's cost c_r and build rate r_r; for
    every moving lab-frame window, x = u_s dt / (skin_d d) (the surface's displacement per step in
    skins) and the extra builds per step dr = builds / steps - r_r.  builds_per_surface_step =
    sum(x dr) / sum(x^2) and build_cost = sum(dr (c / c_r - 1)) / sum(dr^2), least squares through
    the origin (no speed, no extra cost).  The co-moving-frame windows are not fitted: predicted
    with the frame's fastest displacement, max(u_s - U, U), they check the model.  The windows at
    rest with a larger skin than the smallest give skin_cost_per_d: c_r(skin) / c_r(smallest) - 1 =
    skin_cost_per_d (skin - smallest), least squares through the origin (the neighbour factor N).
    """
    def f(r, k):
        return num(r[k]) if isinstance(r[k], str) else float(r[k])

    rest: dict[tuple, list[dict]] = {}
    for r in rows:
        if f(r, "u_surface") == 0:
            rest.setdefault((f(r, "h_d"), f(r, "skin_d")), []).append(r)
    if not rest:
        raise ValueError("cost model: the timing study has no window at rest (u_surface 0)")
    base = {k: (np.mean([f(r, "ns_per_atom_step") for r in rs]), np.mean([f(r, "builds") / f(r, "steps") for r in rs]))
            for k, rs in rest.items()}
    moving = [r for r in rows if f(r, "u_surface") > 0 and (f(r, "h_d"), f(r, "skin_d")) in base]
    if not any(f(r, "frame_speed") == 0 for r in moving):
        raise ValueError("cost model: the timing study has no moving lab-frame window")

    def terms(r):
        c_r, r_r = base[(f(r, "h_d"), f(r, "skin_d"))]
        u = max(f(r, "u_surface") - f(r, "frame_speed"), f(r, "frame_speed"))  # fastest displacement
        x = u * f(r, "dt_s") / (f(r, "skin_d") * f(r, "d"))
        return x, f(r, "builds") / f(r, "steps") - r_r, f(r, "ns_per_atom_step") / c_r

    lab = np.array([terms(r) for r in moving if f(r, "frame_speed") == 0])
    x, dr, ratio = lab.T
    kappa = float(np.sum(x * dr) / np.sum(x * x))
    beta = float(np.sum(dr * (ratio - 1.0)) / np.sum(dr * dr))
    check = np.array([terms(r) for r in moving])
    predicted = 1.0 + beta * kappa * check[:, 0]
    framed = np.array([f(r, "frame_speed") > 0 for r in moving])
    out = {"builds_per_surface_step": kappa, "build_cost": beta, "n_windows": len(moving),
           "n_frame_windows": int(framed.sum()),
           "measured_over_predicted": [float((check[:, 2] / predicted).min()), float((check[:, 2] / predicted).max())],
           "source": "results/timing.csv (lrobench/performance/timing.py)",
           "machine": str(moving[0]["machine"])}
    # A larger skin at rest: more pairs per atom, a higher cost per atom-step, relative to the
    # smallest skin of the same thickness; least squares through the origin in (skin - smallest).
    ref_skin = min(k[1] for k in base)
    grow = np.array([(k[1] - ref_skin, c / base[(k[0], ref_skin)][0] - 1.0) for k, (c, _) in base.items()
                     if k[1] > ref_skin and (k[0], ref_skin) in base])
    if len(grow):
        out["skin_cost_per_d"] = float(np.sum(grow[:, 0] * grow[:, 1]) / np.sum(grow[:, 0] ** 2))
        out["skin_ref_d"] = float(ref_skin)
        out["n_skin_pairs"] = len(grow)
    if framed.any():
        out["frame_windows_measured_over_predicted"] = [float((check[framed, 2] / predicted[framed]).min()),
                                                        float((check[framed, 2] / predicted[framed]).max())]
    return out


def scaling_csv(records, csv, log=None) -> None:
    """Snakemake step: scaling.csv from the run records of the scaling and pareto studies."""
    write_csv(csv, run_rows(records), COLUMNS)


def cost_model_json(csv, json, timing, ranks=None, paper=None, paper_configs=(), log=None) -> None:
    """Snakemake step: fit scaling.csv, timing.csv (and ranks.csv when measured) into cost_model.json.

    With ``paper`` (paper_cost_check.csv) and the configs of that set, the build cost and a
    thickness term are refitted on the set's own runs (``paper_refit``); the timing study's build
    cost is kept as ``build_cost_timing``."""
    ranks_rows = read_csv(ranks) if ranks else None
    model = fit(read_csv(csv), ranks_rows)
    model["speed"] = fit_speed(read_csv(timing))
    if paper:
        from analysis.scenes import cases_from_config, load_config

        from lrobench.performance.paper_refit import refit

        cases = {(c.scene, c.name): c for c in cases_from_config(load_config(*paper_configs))}
        h_ref = max(num(r["h_d"]) if isinstance(r["h_d"], str) else float(r["h_d"]) for r in read_csv(csv))
        model["speed"]["build_cost_timing"] = model["speed"]["build_cost"]
        model["speed"].update(refit(read_csv(paper), cases, model["speed"]["builds_per_surface_step"], h_ref))
    model["command"] = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 results/cost_model.json"
    write_json(json, model)


def predicted_cpu_s(model: dict, row: dict) -> float:
    """CPU [s] the model predicts for one scaling.csv row (its own atoms and steps)."""
    f = model["flow"]
    factor = f["pair_style_factor"][row["pair_style"]]
    per = (f["cpu_per_atom_step_s"] + f["cpu_per_atom_step_per_dt"] * num(row["dt_s"])) * factor
    return per * num(row["atoms"]) * num(row["steps"]) + f["overhead_s"]
