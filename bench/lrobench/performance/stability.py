"""Where the integration breaks: settle + slope + flat runs at (E, h_d, dt_factor) cells.

Each run is one case of a ``slope+flat`` scene of the project's ``in.flow.lmp``,
settled at its own numerics (the settled, static layer is the most sensitive
state) through :mod:`analysis.dem.simulate`.  A failure is recorded, not raised.
Criteria, each reported separately in ``stability.csv``:

  lost_atoms  LAMMPS "Lost atoms" / "Out of range atoms" (settling or flow)
  nan         NaN in the output
  settle      the layer does not come to rest within the settle window and its kinetic
              energy stopped decaying (median log10 KE of the last quarter of the thermo
              lines within PLATEAU_DECADES of the previous quarter's); a layer still
              decaying is *inconclusive*, not unstable
  flat_ke     kinetic energy grows on the flat plane (end, or anywhere in its second half,
              above its value at the end of the slope), or the COM is not at rest in time
  overlap     largest grain overlap > overlap_limit_d (separate: modelled by the overlap fit)

The time-step boundary of a cell (E, h) is the largest dt_factor passing lost_atoms,
nan, settle and flat_ke below the smallest one failing any of them.
``stability_map.json`` merges these re-measured cells with the earlier map (config
``bench.studies.stability.earlier``), saying for every cell where its numbers come
from, and fits the largest-overlap model; :mod:`analysis.dem.stability` reads it.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from analysis.dem.launch import LammpsRunError

from lrobench.runs import Measured, run_flow, settle_packing
from lrobench.tables import machine, now_utc, num, read_csv, write_csv, write_json

PLATEAU_DECADES = 0.1
KE_FLOOR_GD = 1e-5  # KE per mass below KE_FLOOR_GD * g * d counts as at rest
TIME_STEP_CRITERIA = ("lost_atoms", "nan", "settle", "flat_ke")
E_REF = 1.31e10   # the overlap model is written in the load of a 24 d layer at the paper's E
H_REF_D = 24


def load(E: float, h_d: float, d: float, rho_p: float, g: float) -> float:
    """Dimensionless load Pi = rho_p g h / E at the base of an h_d-thick layer."""
    return rho_p * g * h_d * d / E


# ----- one run -------------------------------------------------------------------------
def _settle_ke_quartiles(text: str) -> list[float]:
    """Median log10(KE per mass) over each quarter of the settle thermo lines (step time ke cpuremain)."""
    ke = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit():
            try:
                ke.append(max(float(parts[2]), 1e-30))
            except ValueError:
                continue
    n = len(ke)
    if n < 8:
        return []
    return [float(np.median(np.log10(ke[i * n // 4:(i + 1) * n // 4]))) for i in range(4)]


def _failure(message: str) -> str:
    """Which criterion a LammpsRunError message names."""
    if "Lost atoms" in message or "Out of range atoms" in message or "left the box" in message:
        return "lost_atoms"
    if "NaN" in message:
        return "nan"
    if "largest grain overlap" in message:
        return "overlap"
    if "did not come to rest while settling" in message or "not settled" in message:
        return "settle"
    if "travelled only" in message or "barely moved" in message:
        return "no_flow"
    if "still moving" in message or "at the end of the flat stage" in message:
        return "flat_ke"
    return "error"


def _overlap_in(message: str) -> float:
    m = re.search(r"largest grain overlap ([0-9.eE+-]+) d", message)
    return float(m.group(1)) if m else math.nan


def stability_run(case, record, log) -> None:
    """Snakemake step: settle and flow one cell's case; record what failed (never raises on LAMMPS)."""
    folder = Path(record).with_suffix("")
    g, d = case.material["g"], case.material["d"]
    rec = {"E": case.numerics["E"], "dt_factor": case.numerics["dt_factor"], "h_d": case.h_d,
           "width_d": case.width_d, "seed": case.seed, "theta": case.theta, "date": now_utc(),
           "machine": machine(), "cpu_s": 0.0, "wall_s": 0.0, "settled": False, "settle_failure": None,
           "flow_failure": None, "error": None, "overlap_settle_d": math.nan, "overlap_flow_d": math.nan}
    settle_out, flow_out = folder / "settle.out", folder / "flow.out"
    folder.mkdir(parents=True, exist_ok=True)
    # CPU is measured here too, so that a failed run's cost is counted
    with open(settle_out, "w") as stream, Measured() as m:
        try:
            s = settle_packing(case, folder / "packing", log=stream)
            rec.update(settled=True, overlap_settle_d=s["max_overlap_d"], settle_sim_s=s["sim_s"],
                       lammps=s["lammps_version"])
        except LammpsRunError as err:
            rec.update(settle_failure=_failure(str(err)), error=str(err), overlap_settle_d=_overlap_in(str(err)))
    rec["cpu_s"], rec["wall_s"] = m.cpu_s, m.wall_s
    rec["settle_logke_quartiles"] = _settle_ke_quartiles(settle_out.read_text(errors="replace"))
    if rec["settled"]:
        with open(flow_out, "w") as stream, Measured() as m:
            try:
                f = run_flow(case, folder / "packing", folder / "flow", log=stream)
                rec["overlap_flow_d"] = f["max_overlap_d"]
                rec.update(_flat_facts(f["com"], g, d))
            except LammpsRunError as err:
                rec.update(flow_failure=_failure(str(err)), error=str(err), overlap_flow_d=_overlap_in(str(err)))
        rec["cpu_s"] += m.cpu_s
        rec["wall_s"] += m.wall_s
    write_json(record, rec)
    Path(log).write_text(json.dumps({k: rec[k] for k in ("settled", "settle_failure", "flow_failure", "error")}))


def _flat_facts(com: dict, g: float, d: float) -> dict:
    stage, ke, v = (np.asarray(com[k]) for k in ("stage", "ke", "v_com"))
    slope, flat = stage == 1, stage == 2
    out = {"slope_v_end": float(v[slope][-1]) if slope.any() else math.nan}
    if flat.any():
        kf = ke[flat]
        out.update(flat_ke_start=float(ke[slope][-1]) if slope.any() else float(kf[0]),
                   flat_ke_end=float(kf[-1]), flat_ke_max_late=float(kf[len(kf) // 2:].max()),
                   flat_v_end=float(v[flat][-1]))
    return out


# ----- classification and tables -------------------------------------------------------
def classify(rec: dict, overlap_limit_d: float, g: float = 9.81, d: float = 0.1) -> dict:
    """Criterion flags (True = failed, None = not reached) and the verdict of one run."""
    fail = rec.get("settle_failure") or rec.get("flow_failure")
    flags = {"lost_atoms": fail == "lost_atoms", "nan": fail == "nan"}
    overlaps = [v for v in (rec.get("overlap_settle_d"), rec.get("overlap_flow_d"))
                if v is not None and math.isfinite(v)]
    flags["max_overlap_d"] = max(overlaps) if overlaps else math.nan
    flags["overlap"] = bool(overlaps and max(overlaps) > overlap_limit_d) or fail == "overlap"
    q = rec.get("settle_logke_quartiles") or []
    decaying = len(q) == 4 and q[3] < q[2] - PLATEAU_DECADES
    not_settled = rec.get("settle_failure") == "settle"
    flags["settle"] = not_settled and not decaying
    if rec.get("settled"):
        floor = KE_FLOOR_GD * g * d
        if rec.get("flow_failure") == "flat_ke":
            flags["flat_ke"] = True
        elif rec.get("flow_failure"):
            flags["flat_ke"] = None
        else:
            start = max(rec["flat_ke_start"], floor)
            flags["flat_ke"] = bool(rec["flat_ke_end"] > start or rec["flat_ke_max_late"] > start)
    else:
        flags["flat_ke"] = None
    failed = [c for c in TIME_STEP_CRITERIA if flags[c]]
    if failed:
        verdict = "unstable: " + "+".join(failed)
    elif not_settled and decaying:
        verdict = "inconclusive: kinetic energy still decaying at the end of the settle window"
    elif rec.get("flow_failure") == "no_flow":
        verdict = "inconclusive: the layer did not flow on the slope"
    elif fail in ("error",):
        verdict = f"error: {rec.get('error')}"
    else:
        verdict = "stable"
    flags["stable"] = verdict == "stable"
    flags["verdict"] = verdict + (" (overlap above the limit)" if flags["overlap"] else "")
    return flags


COLUMNS = ["E", "dt_factor", "h_d", "width_d", "pi_load", "stable", "verdict", "lost_atoms", "nan", "settle",
           "flat_ke", "overlap", "max_overlap_d", "overlap_settle_d", "overlap_flow_d", "flat_ke_start",
           "flat_ke_end", "slope_v_end", "flat_v_end", "cpu_s", "wall_s", "date", "machine", "lammps", "error"]


def boundary(rows: list[dict]) -> list[dict]:
    """Per (E, h_d): largest stable and smallest unstable dt_factor and what failed there."""
    cells = {}
    for r in rows:
        cells.setdefault((float(r["E"]), float(r["h_d"])), []).append(r)
    out = []
    for (E, h), rs in sorted(cells.items()):
        rs = sorted(rs, key=lambda r: float(r["dt_factor"]))
        bad = [float(r["dt_factor"]) for r in rs if any(_true(r[c]) for c in TIME_STEP_CRITERIA)]
        ok = [float(r["dt_factor"]) for r in rs if _true(r["stable"]) and (not bad or float(r["dt_factor"]) < min(bad))]
        first_bad = next((r for r in rs if bad and float(r["dt_factor"]) == min(bad)), None)
        out.append({"E": E, "h_d": h, "pi_load": float(rs[0]["pi_load"]),
                    "largest_stable_dt_factor": max(ok) if ok else None,
                    "smallest_unstable_dt_factor": min(bad) if bad else None,
                    "criterion": next((c for c in TIME_STEP_CRITERIA if first_bad and _true(first_bad[c])), None),
                    "dt_factors_run": " ".join(f"{float(r['dt_factor']):g}" for r in rs),
                    "inconclusive_dt": " ".join(f"{float(r['dt_factor']):g}" for r in rs
                                                if str(r["verdict"]).startswith("inconclusive")) or None,
                    "date": max(r["date"] for r in rs)})
    return out


def _true(v) -> bool:
    return v is True or v == "True"


def stability_tables(records, csv, boundary_csv, overlap_limit_d: float, material: dict, log=None) -> None:
    """Snakemake step: stability.csv (one row per run) and stability_boundary.csv (one per cell)."""
    rows = []
    for path in records:
        rec = json.loads(open(path).read())
        flags = classify(rec, overlap_limit_d, material["g"], material["d"])
        rows.append({**rec, **flags, "pi_load": load(rec["E"], rec["h_d"], material["d"], material["rho_p"],
                                                     material["g"])})
    rows.sort(key=lambda r: (r["h_d"], r["E"], r["dt_factor"]))
    write_csv(csv, rows, COLUMNS)
    write_csv(boundary_csv, boundary(rows))


# ----- the map -------------------------------------------------------------------------
def _evidence(stability_rows: list[dict], earlier: dict | None) -> dict:
    """(E, h_d) -> [(dt_factor, outcome, criterion, source)] from the re-scan and the earlier scan.

    outcome is "stable", "unstable" or "inconclusive"; the earlier scan contributes
    its largest stable and smallest unstable factor of each cell and its blow-ups.
    """
    ev: dict = {}
    for r in stability_rows:
        key = (float(r["E"]), float(r["h_d"]))
        failed = next((c for c in TIME_STEP_CRITERIA if _true(r[c])), None)
        outcome = "unstable" if failed else ("stable" if _true(r["stable"]) else "inconclusive")
        ev.setdefault(key, []).append((float(r["dt_factor"]), outcome, failed, f"re-measured {r['date'][:10]}"))
    for c in (earlier or {}).get("cells", []):
        key = (float(c["E"]), float(c["h_d"]))
        ev.setdefault(key, []).append((float(c["largest_stable_dt_factor"]), "stable", None, "earlier"))
        ev[key].append((float(c["smallest_unstable_dt_factor"]), "unstable", c["criterion"], "earlier"))
    for E, dt, h in (earlier or {}).get("blowups", []):
        if (float(E), float(h)) in ev:
            ev[(float(E), float(h))].append((float(dt), "unstable", "lost_atoms", "earlier"))
    return ev


def build_map(stability_rows: list[dict], scaling_rows: list[dict], earlier: dict | None, material: dict,
              overlap_limit_d: float) -> dict:
    """The stability map from the re-scan and the earlier scan, and the overlap fit.

    A time step counts as stable only if no scan saw it (or a smaller one) fail or
    stay undecided: in each cell the smallest unstable factor is the smallest that
    failed in either scan, the largest stable the largest that passed below it and
    below every factor of the re-scan that was still settling at the end of the window.  Every cell lists
    the evidence with its source.  Inputs are rows of stability.csv and scaling.csv
    (dicts of strings, as read back).
    """
    d, rho_p, g = material["d"], material["rho_p"], material["g"]
    dates = sorted(r["date"] for r in stability_rows)
    cells = []
    for (E, h), events in sorted(_evidence(stability_rows, earlier).items()):
        # on equal dt_factor the re-measured run is quoted rather than the earlier one
        fails = sorted((dt, src == "earlier", crit, src) for dt, outcome, crit, src in events if outcome == "unstable")
        hi = (fails[0][0], fails[0][2], fails[0][3]) if fails else None
        # a factor that did not settle within the window is not unstable, but nothing above it is stable
        undecided = sorted(dt for dt, outcome, _c, _s in events if outcome == "inconclusive")
        ceiling = min([math.inf] + ([hi[0]] if hi else []) + undecided)
        passes = sorted((dt, src != "earlier", src) for dt, outcome, _c, src in events
                        if outcome == "stable" and dt < ceiling)
        lo = (passes[-1][0], passes[-1][2]) if passes else None
        ends = {lo[1].split()[0] if lo else None, hi[2].split()[0] if hi else None} - {None}
        cell = {"E": E, "h_d": h, "pi_load": load(E, h, d, rho_p, g),
                "largest_stable_dt_factor": lo[0] if lo else None, "largest_stable_source": lo[1] if lo else None,
                "smallest_unstable_dt_factor": hi[0] if hi else None,
                "smallest_unstable_source": hi[2] if hi else None, "criterion": hi[1] if hi else None,
                "source": "re-measured" if ends == {"re-measured"} else ("earlier" if ends == {"earlier"}
                                                                          else "re-measured and earlier"),
                "evidence": [{"dt_factor": dt, "outcome": outcome, "criterion": crit, "source": src}
                             for dt, outcome, crit, src in sorted(events)]}
        if undecided:
            cell["inconclusive_dt_factors"] = undecided
        if lo is None:
            cell["note"] = "no stable time step known below the smallest unstable one: not part of the boundary"
        cells.append(cell)
    blowups = [{"E": float(r["E"]), "dt_factor": float(r["dt_factor"]), "h_d": float(r["h_d"]),
                "source": f"re-measured {r['date'][:10]}"} for r in stability_rows if _true(r["lost_atoms"])]
    seen = {(b["E"], b["dt_factor"], b["h_d"]) for b in blowups}
    for E, dt, h in (earlier or {}).get("blowups", []):
        if (float(E), float(dt), float(h)) not in seen:
            blowups.append({"E": float(E), "dt_factor": float(dt), "h_d": float(h), "source": "earlier"})

    # Largest overlap of a run: every stable stability run and every scaling.csv run.
    pts = [(num(r["pi_load"]), num(r["max_overlap_d"])) for r in stability_rows if _true(r["stable"])]
    # a run = its packing's settling + its flow, as for a stability run
    settled = {(r["packing_fidelity"], r["packing"]): num(r["max_overlap_d"]) for r in scaling_rows
               if r["stage"] == "settle"}
    pts += [(load(num(r["E"]), num(r["h_d"]), d, rho_p, g),
             max(num(r["max_overlap_d"]), settled.get((r["packing_fidelity"], r["packing"]), 0.0)))
            for r in scaling_rows if r["stage"] == "flow"]
    pts = [(p, o) for p, o in pts if math.isfinite(o) and o > 0]
    pi_ref = load(E_REF, H_REF_D, d, rho_p, g)
    x = np.log(np.array([p for p, _ in pts]) / pi_ref)
    y = np.log(np.array([o for _, o in pts]))
    k, c = np.polyfit(x, y, 1)
    overlap = {"pi_ref": pi_ref, "exponent": float(k), "a_typical": float(np.exp(c)),
               "a_envelope": float(np.exp(c + (y - (c + k * x)).max())), "n_runs": len(pts),
               "pi_range": [float(min(p for p, _ in pts)), float(max(p for p, _ in pts))],
               "source": "log-log least squares of the largest overlap [d] (settling and flow) of every stable "
                         "stability.csv run and every flow of scaling.csv; the envelope is raised to cover every run"}
    return {
        "description": "Measured numerical stability of the project's decks (analysis.dem.stability), built by "
                       "bench/lrobench/performance/stability.py from results/stability.csv, results/scaling.csv "
                       "and the earlier cells of bench/config/suite.yaml",
        "scan": {"criteria": list(TIME_STEP_CRITERIA), "overlap_limit_d": overlap_limit_d,
                 "earlier_source": (earlier or {}).get("source"),
                 "measured": {"first": dates[0] if dates else None, "last": dates[-1] if dates else None,
                              "machine": stability_rows[0]["machine"] if stability_rows else None}},
        "cells": cells,
        "blowups": blowups,
        "overlap": overlap,
    }


def stability_map_json(csv, json, png, earlier, overlap_limit_d: float, material: dict, scaling=None,
                       log=None) -> None:
    """Snakemake step: stability_map.json and stability.png from the tracked tables."""
    rows = read_csv(csv)
    smap = build_map(rows, read_csv(scaling) if scaling else [], earlier, material, overlap_limit_d)
    smap["command"] = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 results/stability_map.json"
    write_json(json, smap)
    plot(rows, smap, png)


def plot(rows: list[dict], smap: dict, path) -> None:
    """stability.png: dt_factor x E per thickness; filled = re-measured runs, open circles = earlier scan."""
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hs = sorted({c["h_d"] for c in smap["cells"]})
    fig, axes = plt.subplots(1, len(hs), figsize=(3.8 * len(hs), 3.6), sharey=True, squeeze=False)
    style = {"stable": ("o", "tab:green"), "settle": ("v", "tab:brown"), "flat_ke": ("^", "tab:purple"),
             "lost_atoms": ("x", "tab:red"), "nan": ("x", "k"), "inconclusive": ("D", "0.5")}
    for ax, h in zip(axes[0], hs):
        for r in (r for r in rows if float(r["h_d"]) == h):
            kind = ("stable" if _true(r["stable"]) else
                    next((c for c in ("lost_atoms", "nan", "settle", "flat_ke") if _true(r[c])), "inconclusive"))
            m, col = style[kind]
            ax.scatter(float(r["dt_factor"]), float(r["E"]), marker=m, color=col, s=50, label=kind)
        for c in (c for c in smap["cells"] if c["h_d"] == h):
            for e in (e for e in c["evidence"] if e["source"] == "earlier"):
                col = "tab:green" if e["outcome"] == "stable" else "tab:red"
                ax.scatter(e["dt_factor"], c["E"], marker="o", facecolors="none", edgecolors=col, s=90,
                           label=f"earlier scan: {e['outcome']}")
            if c["largest_stable_dt_factor"]:
                ax.scatter(c["largest_stable_dt_factor"], c["E"], marker="|", color="k", s=300, label="map: largest stable")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"h = {h:g} d", fontsize=9)
        ax.set_xlabel("dt_factor")
    axes[0][0].set_ylabel("E [Pa]")
    handles = {}
    for ax in axes[0]:
        for hd, lb in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lb, hd)
    fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=len(handles), fontsize=7)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    tmp = f"{path}.tmp.png"
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, path)
