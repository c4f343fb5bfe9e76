#!/usr/bin/env python
"""Numerical-stability stress test: time-step factor x stiffness x thickness.

    .venv/bin/python bench/stability_scan.py            # runs (cached) + bench/results/stability.csv + .png
    .venv/bin/python bench/stability_scan.py --plot     # only the csv and figure from the cached runs

Each run: a loose 16 d wide layer settles (at most SETTLE_S after the fall),
flows SLOPE_S on a 24 deg slope, then FLAT_S on the flat plane.  Decks are the
project's (analysis.dem.decks), run by hand in WORK/stability/<key>/ so that the
output of a failed run stays for the classification.  Criteria (each reported
separately in the csv):

  lost_atoms   LAMMPS "Lost atoms" / "Out of range atoms"
  nan          NaN or inf in the thermo / COM output
  overlap      largest grain overlap > OVERLAP_LIMIT_D (settled dump + 30 flow snapshots)
  flat_ke      kinetic energy per mass grows on the flat plane: at the end of the flat stage,
               or anywhere in its second half, above its value at the start of the flat stage
               (and above KE_FLOOR_GD * g d)
  settle       energy does not decay while settling: not at rest after the settle window AND
               the median log10 KE of its last quarter is within PLATEAU_DECADES of the
               previous quarter's (a layer still settling slowly is 'inconclusive', not unstable)

For each (E, h), dt_factor is raised until a run blows up (lost atoms or NaN);
larger factors are then not run (marked 'skipped' = unstable by extrapolation).
"""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import lro_bench as b
from analysis.dem import decks, stages
from analysis.dem.grains import max_overlap
from analysis.dem.lammps_output import read_ave_time, read_log
from analysis.dem.lammps_runtime import lmp_executable

OUT = b.WORK / "stability"
RECORDS = b.RESULTS / "stability_runs"
E_VALUES = (1.31e8, 1.31e9, 1.31e10)
H_VALUES = (6, 24, 48)
DT_VALUES = (5, 10, 20, 30, 45, 60, 90, 120, 180, 240)
SMALL_DT_ONLY_BELOW_E = 2e8  # dt_factor 5 is run only for the softest E (it settles slowly)
WIDTH_D = 16
THETA = 24.0
SETTLE_S = 25.0  # settle at most this long after the fall time (the workflow allows 30 s)
PLATEAU_DECADES = 0.1  # not settled and log10 KE fell by less than this over the last quarter: not decaying
SLOPE_S = 2.0
FLAT_S = 3.0
OVERLAP_LIMIT_D = 0.05
V_STOP = 0.005
KE_FLOOR_GD = 1e-5  # KE/mass below this * g d counts as at rest


def spec(E, dt, h, seed=1):
    return {"E": E, "dt_factor": dt, "h_d": h, "width_d": WIDTH_D, "theta": THETA, "seed": seed,
            "duration_s": SLOPE_S, "profiles_every_s": None, "overlap_checks": 30, "com_every_s": 0.02}


FLAT_BLOCK = """
# ----- stability test: flat plane for {flat_s} s ------------------------------
unfix           gravity
fix             gravity flow gravity {g} vector 0.0 -1.0 0.0
variable        stage equal 2
run             {flat_steps}
print           "LONGRUNOUT flat_end time $(time) x_com $(v_x_com) v_com $(v_v_com) ke $(v_ke)"
"""


def _lmp(folder: Path, deck: str) -> tuple[int, float, float, str]:
    c0, t0 = b.child_cpu(), time.monotonic()
    proc = subprocess.run([lmp_executable(), "-in", deck, "-log", "log." + deck, "-echo", "none"], cwd=folder,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc.returncode, b.child_cpu() - c0, time.monotonic() - t0, proc.stdout


def run_one(E, dt, h) -> dict:
    s = b.full_spec(spec(E, dt, h))
    key = b._key(s)
    path = RECORDS / f"{key}.json"
    if path.exists():
        return json.loads(path.read_text())
    RECORDS.mkdir(parents=True, exist_ok=True)
    folder = OUT / key
    folder.mkdir(parents=True, exist_ok=True)
    case = b.make_case(s)
    rec = {"E": E, "dt_factor": dt, "h_d": h, "width_d": WIDTH_D, "key": key, "cpu_s": 0.0, "wall_s": 0.0}
    with b.lammps_lock():
        info = stages.write_initial_packing(case, folder / "initial.data", folder / "in.settle.lmp")
        values = decks.settle_values(case, info["yhi"] - info["ylo"])
        dt_s = values["dt"]
        values["max_time_s"] = round(values["t_min_s"] + SETTLE_S, 3)
        values["max_steps"] = decks.steps(values["max_time_s"], dt_s)
        values["thermo_every"] = max(1, values["max_steps"] // 200)
        (folder / "in.settle.lmp").write_text(decks.render("in.settle.lmp", values))
        rc, cpu, wall, out = _lmp(folder, "in.settle.lmp")
        rec["cpu_s"] += cpu
        rec["wall_s"] += wall
        log = (folder / "log.in.settle.lmp").read_text(errors="replace")
        rec.update(_blowup(out + log, "settle"))
        rec["settle_rc"] = rc
        rec["settled"] = rc == 0 and "LONGRUNOUT settled" in log
        rec["overlap_settle_d"] = math.nan
        if (folder / "settled.dump").exists():
            rec["overlap_settle_d"] = max_overlap(folder / "settled.dump")["max_overlap"] / case.material["d"]
        rec["settle_ke_last"] = _last_thermo_ke(log)
        rec["settle_logke_quartiles"] = _ke_quartiles(log)
        if rec["settled"]:
            layer = stages.layer_geometry(folder / "settled.dump", info["ylo"])
            flow = decks.flow_values(case, layer.y_surface)
            text = decks.render("in.flow.lmp", flow)
            text += FLAT_BLOCK.format(flat_s=FLAT_S, g=case.material["g"], flat_steps=decks.steps(FLAT_S, dt_s))
            (folder / "in.flow.lmp").write_text(text)
            rc, cpu, wall, out = _lmp(folder, "in.flow.lmp")
            rec["cpu_s"] += cpu
            rec["wall_s"] += wall
            log = (folder / "log.in.flow.lmp").read_text(errors="replace")
            rec["flow_rc"] = rc
            b2 = _blowup(out + log, "flow")
            rec["lost_atoms"] = rec["lost_atoms"] or b2["lost_atoms"]
            rec["nan"] = rec["nan"] or b2["nan"]
            rec["error"] = rec.get("error") or b2.get("error")
            rec.update(_flow_facts(folder, case))
    rec["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
    path.write_text(json.dumps(rec, default=float))
    return rec


def _blowup(text: str, stage: str) -> dict:
    lost = "Lost atoms" in text or "Out of range atoms" in text
    errors = [ln.strip() for ln in text.splitlines() if ln.startswith("ERROR") or "LONGRUNOUT ERROR" in ln]
    nan = bool(re.search(r"(?<![\w.])[-+]?(nan|inf)(?![\w.])", text, re.IGNORECASE)) or "Non-numeric" in text
    return {"lost_atoms": lost, "nan": nan, "error": f"{stage}: {errors[-1]}" if errors else None}


def _ke_quartiles(log: str) -> list[float]:
    """Median log10(KE per mass) over each quarter of the settle run (thermo lines)."""
    ke = []
    for line in log.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit():
            try:
                ke.append(max(float(parts[2]), 1e-30))
            except ValueError:
                pass
    n = len(ke)
    if n < 8:
        return []
    return [float(np.median(np.log10(ke[i * n // 4:(i + 1) * n // 4]))) for i in range(4)]


def _last_thermo_ke(log: str) -> float:
    last = math.nan
    for line in log.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit():
            try:
                last = float(parts[2])
            except ValueError:
                last = math.nan
    return last


def _flow_facts(folder: Path, case) -> dict:
    out = {"overlap_flow_d": math.nan, "flat_ke_start": math.nan, "flat_ke_end": math.nan,
           "flat_v_end": math.nan, "slope_v_end": math.nan}
    if (folder / "overlap.dump").exists():
        try:
            out["overlap_flow_d"] = max_overlap(folder / "overlap.dump")["max_overlap"] / case.material["d"]
        except Exception:  # noqa: BLE001  (a blown-up dump may be unreadable)
            out["overlap_flow_d"] = math.inf
    if (folder / "com.txt").exists():
        try:
            s = read_ave_time(folder / "com.txt")
        except Exception:  # noqa: BLE001
            return out
        if s["t"].size:
            if not all(np.all(np.isfinite(v)) for v in s.values()):
                out["nan"] = True
            slope, flat = s["stage"] == 1, s["stage"] == 2
            if slope.any():
                out["slope_v_end"] = float(s["v_com"][slope][-1])
            if flat.any():
                ke = s["ke"][flat]
                out["flat_ke_start"] = float(s["ke"][slope][-1]) if slope.any() else float(ke[0])
                out["flat_ke_end"] = float(ke[-1])
                out["flat_ke_max_late"] = float(np.max(ke[len(ke) // 2:]))
                out["flat_v_end"] = float(s["v_com"][flat][-1])
    return out


def classify(rec: dict) -> dict:
    """Criterion flags (True = this criterion failed) and the overall verdict."""
    g, d = 9.81, 0.1
    floor = KE_FLOOR_GD * g * d
    if rec.get("skipped"):
        return {"lost_atoms": None, "nan": None, "overlap": None, "flat_ke": None, "settle": None,
                "stable": False, "verdict": "skipped (a smaller dt_factor already blew up)"}
    flags = {"lost_atoms": bool(rec.get("lost_atoms")), "nan": bool(rec.get("nan"))}
    ov = np.nanmax([rec.get("overlap_settle_d", np.nan), rec.get("overlap_flow_d", np.nan), -1.0])
    flags["overlap"] = bool(ov > OVERLAP_LIMIT_D) or not np.isfinite(ov)
    q = rec.get("settle_logke_quartiles") or []
    not_settled = not rec.get("settled", False) and not (flags["lost_atoms"] or flags["nan"])
    decaying = len(q) == 4 and q[3] < q[2] - PLATEAU_DECADES
    flags["settle"] = not_settled and not decaying
    still_settling = not_settled and decaying
    ke0, ke1 = rec.get("flat_ke_start", np.nan), rec.get("flat_ke_end", np.nan)
    if rec.get("settled") and not (flags["lost_atoms"] or flags["nan"]) and np.isfinite(ke1):
        flags["flat_ke"] = bool(ke1 > max(ke0, floor) or rec.get("flat_ke_max_late", 0.0) > max(ke0, floor))
    else:
        flags["flat_ke"] = None if not rec.get("settled") else True
    failed = [k for k, v in flags.items() if v]
    flags["max_overlap_d"] = float(ov) if np.isfinite(ov) and ov >= 0 else (math.inf if not np.isfinite(ov) else 0.0)
    flags["stable"] = not failed
    flags["verdict"] = "stable" if not failed else "unstable: " + "+".join(failed)
    if still_settling and not failed:
        flags["stable"] = None
        flags["verdict"] = f"inconclusive: KE still decaying after the {SETTLE_S:g} s settle window"
    return flags


def scan() -> list[dict]:
    rows = []
    for h in H_VALUES:
        for E in E_VALUES:
            blown = False
            for dt in DT_VALUES:
                if dt < 10 and E > SMALL_DT_ONLY_BELOW_E:
                    continue
                if blown:
                    rows.append({"E": E, "dt_factor": dt, "h_d": h, "width_d": WIDTH_D, "skipped": True,
                                 "cpu_s": 0.0})
                    continue
                rec = run_one(E, dt, h)
                c = classify(rec)
                b.log(f"h {h} E {E:.3g} dt {dt}: {c['verdict']} overlap {c['max_overlap_d']:.4f} "
                      f"cpu {rec['cpu_s']:.1f} s {rec.get('error') or ''}")
                rows.append(rec)
                blown = bool(c["lost_atoms"] or c["nan"])
    return rows


def write_outputs(rows: list[dict]) -> None:
    import csv

    cols = ["E", "dt_factor", "h_d", "width_d", "stable", "verdict", "lost_atoms", "nan", "overlap", "flat_ke",
            "settle", "max_overlap_d", "overlap_settle_d", "overlap_flow_d", "flat_ke_start", "flat_ke_end",
            "flat_v_end", "slope_v_end", "cpu_s", "error"]
    out = []
    for r in rows:
        c = classify(r)
        out.append({**{k: r.get(k) for k in cols}, **c})
    with open(b.RESULTS / "stability.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in out:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items() if k in cols})
    _boundary(out)
    _plot(out)


TIME_STEP_CRITERIA = ("lost_atoms", "nan", "flat_ke", "settle")


def _boundary(rows) -> list[dict]:
    """Per (E, h): largest dt_factor passing the time-step criteria, first failure of each criterion."""
    import csv

    table = []
    for h in sorted({r["h_d"] for r in rows}):
        for E in sorted({r["E"] for r in rows}):
            cell = sorted((r for r in rows if r["h_d"] == h and r["E"] == E and not str(r["verdict"]).startswith("skipped")),
                          key=lambda r: r["dt_factor"])
            if not cell:
                continue
            entry = {"E": E, "h_d": h, "pi_load": 2500 * 9.81 * h * 0.1 / E}
            ok = [r["dt_factor"] for r in cell
                  if not any(r[c] for c in TIME_STEP_CRITERIA) and not str(r["verdict"]).startswith("inconclusive")]
            bad = [r["dt_factor"] for r in cell if any(r[c] for c in TIME_STEP_CRITERIA)]
            entry["largest_stable_dt"] = max((dt for dt in ok if not bad or dt < min(bad)), default=None)
            entry["smallest_unstable_dt"] = min(bad, default=None)
            entry["inconclusive_dt"] = " ".join(f"{r['dt_factor']:g}" for r in cell
                                                if str(r["verdict"]).startswith("inconclusive")) or None
            for c in (*TIME_STEP_CRITERIA, "overlap"):
                entry[f"first_fail_{c}"] = next((r["dt_factor"] for r in cell if r[c]), None)
            entry["max_overlap_d_stable"] = max((r["max_overlap_d"] for r in cell if r["dt_factor"] in ok), default=None)
            table.append(entry)
    with open(b.RESULTS / "stability_boundary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    return table


def _plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hs = sorted({r["h_d"] for r in rows})
    fig, axes = plt.subplots(1, len(hs), figsize=(4.2 * len(hs), 3.8), sharey=True)
    style = {"stable": ("o", "tab:green"), "overlap": ("s", "tab:orange"), "flat_ke": ("^", "tab:purple"),
             "settle": ("v", "tab:brown"), "blowup": ("x", "tab:red"), "skipped": ("x", "0.7"),
             "inconclusive": ("D", "0.5")}
    for ax, h in zip(np.atleast_1d(axes), hs):
        for r in (r for r in rows if r["h_d"] == h):
            if r["verdict"].startswith("skipped"):
                kind = "skipped"
            elif r["lost_atoms"] or r["nan"]:
                kind = "blowup"
            elif r["stable"] is None:
                kind = "inconclusive"
            elif r["stable"]:
                kind = "stable"
            else:
                kind = next(k for k in ("settle", "flat_ke", "overlap") if r[k])
            m, c = style[kind]
            ax.scatter(r["dt_factor"], r["E"], marker=m, color=c, s=60, label=kind)
        from analysis.dem.stability import max_stable_dt_factor

        Es = np.geomspace(min(E_VALUES) / 1.5, max(E_VALUES) * 1.5, 50)
        ax.plot([max_stable_dt_factor(E, h) for E in Es], Es, "k--", lw=1, label="max stable dt_factor (fit)")
        ax.axvline(21.6, color="0.5", lw=0.8, ls=":")
        ax.text(22.5, max(E_VALUES) * 1.2, "Rayleigh", fontsize=7, color="0.4")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"h = {h} d, width {WIDTH_D} d")
        ax.set_xlabel("dt_factor (dt / 0.1 d sqrt(rho_p/E))")
    np.atleast_1d(axes)[0].set_ylabel("E [Pa]")
    handles, labels = np.atleast_1d(axes)[-1].get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    for ax in np.atleast_1d(axes)[:-1]:
        hh, ll = ax.get_legend_handles_labels()
        uniq.update(dict(zip(ll, hh)))
    fig.legend(uniq.values(), uniq.keys(), loc="lower center", ncol=7, fontsize=8)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(b.RESULTS / "stability.png", dpi=130)


if __name__ == "__main__":
    if "--plot" in sys.argv:
        recs = [json.loads(p.read_text()) for p in sorted(RECORDS.glob("*.json"))]
        # re-add the skipped cells
        rows = []
        for h in H_VALUES:
            for E in E_VALUES:
                blown = False
                for dt in DT_VALUES:
                    if dt < 10 and E > SMALL_DT_ONLY_BELOW_E:
                        continue
                    match = [r for r in recs if r["E"] == E and r["dt_factor"] == dt and r["h_d"] == h]
                    if match and not blown:
                        rows.append(match[0])
                        c = classify(match[0])
                        blown = bool(c["lost_atoms"] or c["nan"])
                    elif blown:
                        rows.append({"E": E, "dt_factor": dt, "h_d": h, "width_d": WIDTH_D, "skipped": True})
        write_outputs(rows)
    else:
        write_outputs(scan())
