"""How long a steady window the answer needs (issue 20.4): the steady stop replayed on full series.

Figure 3's runs stop when the steady detector (``lammps_inputs/steady.lmp``) finds no trend of
v_COM over a window of ``steady_min_T`` acceleration times T (the deck's blocks, slope within
``steady_k`` standard errors, drift below ``steady_tol``).  This study takes runs followed for a
fixed time well past their stop (``bench/config/steady_window.yaml``: the project workflow with
``slope_stop: duration``), replays the detector on each COM series for several ``steady_min_T``
(:func:`detector_stop`: the deck's block structure from :func:`analysis.dem.decks.steady_values`,
block means of the series' samples, the deck's test in numpy) and fits Figure 3's one-mode curve
(:func:`analysis.science.compare.fit_one_mode`) to the series up to each stop (to the whole series
where the stop is not reached).  Paired by seed against the fit to the whole series (longer than
every stop replayed): the relative difference of v_inf and T, and the simulated time (= CPU) each
window needs.

    python -m lrobench.performance.steady_window RESULTS CONFIG --scene acceleration \
        --min-T 1.5 2 3 --csv steady_window.csv --md steady_window.md
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from lrobench.tables import machine, mean_se, now_utc, write_csv, write_text

COLUMNS = ["scene", "case", "seed", "h_d", "theta", "steady_min_T", "window_s", "stop_s", "v_inf", "T_fit",
           "v_window", "reached", "series_end_s", "date", "machine"]


def detector_stop(t, v, values: dict, dt: float) -> float:
    """First block end [s] at which the deck's steady test passes on the series (t [s], v [m/s]),
    or NaN if it never does.  Block K covers steps ((K-1) nb, K nb]; its means are those of the
    series' samples inside it (the deck averages every ``steady_nevery`` steps)."""
    nb, m = values["steady_block"], values["steady_blocks"]
    W, k, tol, v_stop = (values[key] for key in ("steady_window_s", "steady_k", "steady_tol", "v_stop"))
    t, v = np.asarray(t, float), np.asarray(v, float)
    tb, vb = [], []
    for K in range(1, int(t[-1] / (nb * dt)) + 1):
        inside = (t > (K - 1) * nb * dt) & (t <= K * nb * dt)
        if not inside.any():
            return math.nan
        tb.append(t[inside].mean())
        vb.append(v[inside].mean())
        if K < m:
            continue
        tt, vv = np.array(tb[-m:]), np.array(vb[-m:])
        slope, icpt = np.polyfit(tt, vv, 1)
        res = vv - (icpt + slope * tt)
        se = math.sqrt(res @ res / (m - 2) / np.sum((tt - tt.mean()) ** 2))
        drift = abs(slope) * W / abs(vv.mean())
        if abs(slope) < k * se and drift < tol and vv.mean() > v_stop:
            return K * nb * dt
    return math.nan


def window_rows(results, config, scene: str, min_T: list[float], steady_tol: float = 0.02) -> list[dict]:
    """One row per (run of ``scene`` in ``results``, steady_min_T)."""
    from analysis.dem.decks import steady_values, steps, time_step
    from analysis.post.h5io import read
    from analysis.scenes import cases_from_config, load_config
    from analysis.science.compare import fit_one_mode

    rows = []
    for case in cases_from_config(load_config(config)):
        if case.scene != scene:
            continue
        path = Path(results) / "results" / case.scene / case.name / "com.h5"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no COM series of {case.scene}/{case.name}")
        data = read(path)[0]
        t, v = np.asarray(data["time"], float), np.asarray(data["v_com"], float)
        t, v = t[t > 0], v[t > 0]  # the sample at t = 0 (at rest) is in no block
        dt = time_step(case.material, case.numerics)
        sample_every = max(1, steps(case.outputs["com_every_s"], dt) // 10)
        for m in min_T:
            c = dataclasses.replace(case, slope_stop="steady", steady_min_T=m, steady_tol=steady_tol)
            values = steady_values(c, dt, sample_every)
            stop = detector_stop(t, v, values, dt)
            upto = t <= (stop if math.isfinite(stop) else t[-1])
            fit = fit_one_mode(t[upto], v[upto])
            last = upto & (t > (stop if math.isfinite(stop) else t[-1]) - values["steady_window_s"])
            rows.append({"scene": case.scene, "case": case.name, "seed": case.seed, "h_d": case.h_d,
                         "theta": case.theta, "steady_min_T": m, "window_s": values["steady_window_s"],
                         "stop_s": stop, "v_inf": fit["v_inf_fit"], "T_fit": fit["T_fit"],
                         "v_window": float(v[last].mean()), "reached": math.isfinite(stop),
                         "series_end_s": float(t[-1]), "date": now_utc(), "machine": machine()})
        # the whole series (steady_min_T = inf): the reference, longer than any stop replayed
        fit = fit_one_mode(t, v)
        rows.append({**rows[-1], "steady_min_T": math.inf, "window_s": math.nan, "stop_s": float(t[-1]),
                     "v_inf": fit["v_inf_fit"], "T_fit": fit["T_fit"], "v_window": math.nan, "reached": True})
    return rows


def _value(row: dict, key: str) -> float:
    """A row's value; the simulated time of a stop not reached is the series' length (a lower bound)."""
    if key == "stop_s" and not row["reached"]:
        return row["series_end_s"]
    return row[key]


def paired(rows: list[dict], reference: float) -> list[dict]:
    """Per steady_min_T: paired relative differences against ``reference`` (mean, SE over seeds)."""
    ref = {r["seed"]: r for r in rows if r["steady_min_T"] == reference}
    out = []
    for m in sorted({r["steady_min_T"] for r in rows}):
        sel = [r for r in rows if r["steady_min_T"] == m and r["seed"] in ref]
        entry = {"steady_min_T": m, "n": len(sel), "all_reached": all(r["reached"] for r in sel)}
        for key in ("v_inf", "T_fit", "stop_s"):
            entry[key] = mean_se([_value(r, key) / _value(ref[r["seed"]], key) - 1.0 for r in sel])
        out.append(entry)
    return out


def markdown(rows: list[dict], references=(math.inf, 3.0)) -> str:
    """One table per reference steady_min_T (inf: the whole series)."""
    return "\n".join(_table(rows, ref) for ref in references if any(r["steady_min_T"] == ref for r in rows))


def _table(rows: list[dict], reference: float) -> str:
    from scipy import stats

    one = rows[0]
    lines = [f"Steady window study (`lrobench/performance/steady_window.py`): {one['scene']} h = {one['h_d']:g} d, "
             f"θ = {one['theta']:g}°, seeds {' '.join(str(s) for s in sorted({r['seed'] for r in rows}))}, followed "
             f"{one['series_end_s']:.0f} s; the deck's steady test replayed on each COM series with steady_min_T "
             f"below, Figure 3's one-mode fit up to each stop; paired by seed against "
             + ("the fit to the whole series" if math.isinf(reference) else f"steady_min_T = {reference:g}")
             + " (mean ± standard error; 95 % Student-t half-width in brackets; a stop not reached within the "
             "series: `-`, fitted to the whole series, its simulated time the series' length).", "",
             "| steady_min_T | window [s] | stops [s] | Δ simulated time (CPU) | Δ v_inf | Δ T_fit |",
             "|---|---|---|---|---|---|"]
    for p in paired(rows, reference):
        sel = [r for r in rows if r["steady_min_T"] == p["steady_min_T"]]
        tq = stats.t.ppf(0.975, p["n"] - 1) if p["n"] > 1 else math.nan

        def cell(key):
            mean, se = p[key]
            return f"{100 * mean:+.2f} ± {100 * se:.2f} % [{100 * tq * se:.2f}]"

        stops = " ".join(f"{r['stop_s']:.0f}" if r["reached"] else "-" for r in sel)
        label = "whole series" if math.isinf(p["steady_min_T"]) else f"{p['steady_min_T']:g}"
        window = "" if math.isinf(p["steady_min_T"]) else f"{sel[0]['window_s']:.1f}"
        lines.append(f"| {label} | {window} | {stops} | {cell('stop_s')} | {cell('v_inf')} | {cell('T_fit')} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="working directory of the workflow run (holds results/)")
    ap.add_argument("config")
    ap.add_argument("--scene", default="acceleration")
    ap.add_argument("--min-T", type=float, nargs="+", default=[1.5, 2.0, 3.0])
    ap.add_argument("--reference", type=float, nargs="+", default=[math.inf, 3.0],
                    help="steady_min_T of each table's reference (inf: the whole series)")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    args = ap.parse_args(argv)
    rows = window_rows(args.results, args.config, args.scene, args.min_T)
    write_csv(args.csv, rows, COLUMNS)
    write_text(args.md, markdown(rows, args.reference))
    print(Path(args.md).read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
