#!/usr/bin/env python
"""Turn the cached trade-off runs into bench/results/pareto.csv, pareto.png and pareto.md.

    .venv/bin/python bench/tradeoff_table.py

Error measures (against the reference = paper fidelity, seeds 1-3):
  err_vcom     relative L2 error of the seed-mean v_COM(t), 0 <= t <= 8 s, against the
               reference seed mean (both on the COM output grid)
  err_profile  relative L2 error of the seed-mean velocity profile vx(depth) at t = 8 s
               (fixed t/T: same h), over the bins inside the settled layer
  err_runout   relative error of the flat-plane runout L_COM = x_COM(rest) - x_COM(slope end)
               of one runout case (h 24 d, 20 deg, H_COM = 1 m, seed 1)
  max_overlap  largest grain overlap [d] over all runs of the setting (accel and runout)
  seed_scatter relative L2 norm of the seed-to-seed standard deviation of v_COM(t) over
               the seed-mean curve (the typical distance of one seed from the mean)
  cpu_s        CPU seconds (LAMMPS user+sys) of one case, settling + flow, mean over seeds
  wall_s       wall seconds of the same (on a shared, loaded machine: indicative only)
The default = cheapest setting on the Pareto front (cpu_s, err_vcom) whose err_vcom is
within max(2 %, reference seed scatter) and whose max_overlap passes 0.05 d.
"""
from __future__ import annotations

import csv
import json
import platform
import subprocess

import numpy as np

import lro_bench as b
import run_tradeoff as rt

T_END = 8.0
OVERLAP_OK = 0.05


def _records(name: str, spec: dict) -> tuple[list[dict], dict | None]:
    accel = []
    for seed in rt.SEEDS:
        path = b.RUNS / f"{b.spec_key({**spec, 'seed': seed})}.json"
        if path.exists():
            r = json.loads(path.read_text())
            if r["ok"]:
                accel.append(r)
    path = b.RUNS / f"{b.spec_key(rt.runout_spec(spec))}.json"
    runout = json.loads(path.read_text()) if path.exists() else None
    return accel, (runout if runout and runout["ok"] else None)


def _profile_at(r: dict, t: float) -> tuple[np.ndarray, np.ndarray]:
    p = r["profiles"]
    i = int(np.argmin(np.abs(np.asarray(p["time"]) - t)))
    return np.asarray(p["y"]), np.asarray(p["vx"])[i]


def _profile_on(r: dict, t: float, depth: np.ndarray) -> np.ndarray:
    """Velocity profile of ``r`` at time ``t`` interpolated on the depths ``depth`` (ascending)."""
    y, vx = _profile_at(r, t)
    return np.interp(depth, y, vx)


def runout_length(r: dict) -> float:
    stage = np.asarray(r["com"]["stage"])
    x = np.asarray(r["com"]["x_com"])
    return float(x[-1] - x[stage == 1][-1])


def main():
    settings = rt.settings()
    grid = np.arange(0.05, T_END + 1e-9, 0.05)
    ref_accel, ref_runout = _records("reference", settings["reference"])
    ref_v = np.array([b.vcom_on_grid(r, grid) for r in ref_accel])
    ref_mean = ref_v.mean(axis=0)
    y_ref, _ = _profile_at(ref_accel[0], T_END)
    h = ref_accel[0]["settle"]["h"]
    inside = (y_ref > 0) & (y_ref < h)
    depth = y_ref[inside]
    ref_prof = np.mean([_profile_on(r, T_END, depth) for r in ref_accel], axis=0)
    ref_L = runout_length(ref_runout) if ref_runout else np.nan

    rows, failed = [], []
    for name, spec in settings.items():
        accel, runout = _records(name, spec)
        if not accel:
            path = b.RUNS / f"{b.spec_key({**spec, 'seed': 1})}.json"
            if path.exists():  # every run of this setting failed: one row saying why
                err = json.loads(path.read_text()).get("error", "")
                s = b.full_spec(spec)
                failed.append({"setting": name, "E": s["E"], "dt_factor": s["dt_factor"], "width": s["width_d"],
                               "ranks": s["ranks"], "pair_style": s["pair_style"], "status": "failed: " + (
                                   "lost atoms" if "Lost atoms" in err else err[:80])})
            continue
        s = b.full_spec(spec)
        v = np.array([b.vcom_on_grid(r, grid) for r in accel])
        mean = v.mean(axis=0)
        err_v = float(np.linalg.norm(mean - ref_mean) / np.linalg.norm(ref_mean))
        scatter = float(np.linalg.norm(v.std(axis=0, ddof=1)) / np.linalg.norm(mean)) if len(v) > 1 else np.nan
        if all("profiles" in r for r in accel):
            prof = np.mean([_profile_on(r, T_END, depth) for r in accel], axis=0)
            err_p = float(np.linalg.norm(prof - ref_prof) / np.linalg.norm(ref_prof))
        else:
            err_p = np.nan
        err_L = abs(runout_length(runout) - ref_L) / ref_L if runout else np.nan
        Ls = [runout_length(json.loads(p.read_text())) for seed in rt.SEEDS
              if (p := b.RUNS / f"{b.spec_key({**rt.runout_spec(spec), 'seed': seed})}.json").exists()
              and json.loads(p.read_text())["ok"]]
        runout_scatter = float(np.std(Ls, ddof=1) / np.mean(Ls)) if len(Ls) > 2 else np.nan
        overlaps = [r["flow"]["max_overlap_d"] for r in accel] + ([runout["flow"]["max_overlap_d"]] if runout else [])
        overlaps += [r["settle"]["max_overlap_d"] for r in accel]
        rows.append({
            "setting": name, "E": s["E"], "dt_factor": s["dt_factor"], "width": s["width_d"], "ranks": s["ranks"],
            "pair_style": s["pair_style"], "skin_d": s["skin_d"], "com_every_s": s["com_every_s"],
            "dumps": s["dumps_every_s"] is not None,
            "cpu_s": float(np.mean([b.total_cpu(r) for r in accel])),
            "wall_s": float(np.mean([r["settle"]["settle_wall_s"] + r["flow"]["wall_s"] for r in accel])),
            "flow_cpu_s": float(np.mean([r["flow"]["cpu_s"] for r in accel])),
            "err_vcom": err_v, "err_profile": err_p, "err_runout": err_L, "max_overlap": float(max(overlaps)),
            "seed_scatter": scatter, "n_seeds": len(accel), "runout_L_m": runout_length(runout) if runout else np.nan,
            "runout_seed_scatter": runout_scatter, "v_end": float(mean[-1]),
            "is_reference": name == "reference", "status": "ok",
        })
    ref_row = next(r for r in rows if r["is_reference"])
    tol = max(0.02, ref_row["seed_scatter"])
    # Pareto front over (cpu_s, err_vcom) among runs passing the overlap check
    ok = [r for r in rows if r["max_overlap"] <= OVERLAP_OK and r["n_seeds"] >= 3]
    for r in rows:
        r["on_front"] = r in ok and not any(
            o["cpu_s"] <= r["cpu_s"] and o["err_vcom"] <= r["err_vcom"] and o is not r
            and (o["cpu_s"] < r["cpu_s"] or o["err_vcom"] < r["err_vcom"]) for o in ok)
    eligible = [r for r in rows if r["on_front"] and r["err_vcom"] <= tol and not r["dumps"]]
    default = min(eligible, key=lambda r: r["cpu_s"]) if eligible else None
    for r in rows:
        r["is_default"] = r is default
        r["speedup"] = ref_row["cpu_s"] / r["cpu_s"]
    cols = ["setting", "E", "dt_factor", "width", "ranks", "pair_style", "cpu_s", "wall_s", "err_vcom",
            "err_profile", "err_runout", "max_overlap", "seed_scatter", "is_reference", "is_default",
            "skin_d", "com_every_s", "dumps", "flow_cpu_s", "n_seeds", "v_end", "on_front", "speedup",
            "runout_L_m", "runout_seed_scatter", "status"]
    with open(b.RESULTS / "pareto.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in sorted(rows, key=lambda r: -r["cpu_s"]):
            w.writerow({k: (f"{r[k]:.4g}" if isinstance(r[k], float) else r[k]) for k in cols})
        for r in failed:
            w.writerow({k: r.get(k, "") for k in cols})
    _markdown(rows, tol, default, failed)
    _plot(rows, tol, default)
    print(f"tolerance max(2%, ref seed scatter) = {tol:.4f}; default = {default and default['setting']}; "
          f"speed-up {default and ref_row['cpu_s'] / default['cpu_s']:.1f}x")


def machine() -> str:
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    return f"{cpu}, nproc = {nproc}, {platform.system()} {platform.release()}"


def _markdown(rows, tol, default, failed=()):
    lines = [f"Machine: {machine()}; LAMMPS 22 Jul 2025 (PyPI wheel), serial unless `ranks` = 2. "
             f"Case: h = 24 d, 20 deg slope, 8 s of flow, seeds 1-3; CPU = settling + flow, one case.",
             "", "| setting | E [Pa] | dt_factor | width [d] | ranks | pair style | CPU [s] | speed-up | "
             "err v_COM | err profile | err runout | max overlap [d] | seed scatter |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: -r["cpu_s"]):
        mark = " **(reference)**" if r["is_reference"] else (" **(default)**" if r["is_default"] else "")
        ps = "granular" if r["pair_style"] == "granular" else "hertz/history"
        lines.append(f"| {r['setting']}{mark} | {r['E']:.3g} | {r['dt_factor']:g} | {r['width']:g} | {r['ranks']} | "
                     f"{ps} | {r['cpu_s']:.1f} | {r['speedup']:.0f} | {r['err_vcom']:.3f} | {r['err_profile']:.3f} | "
                     f"{r['err_runout']:.3f} | {r['max_overlap']:.3f} | {r['seed_scatter']:.3f} |")
    for r in failed:
        lines.append(f"| {r['setting']} | {r['E']:.3g} | {r['dt_factor']:g} | {r['width']:g} | {r['ranks']} | "
                     f"{r['pair_style']} | {r['status']} | | | | | | |")
    lines.append("")
    lines.append(f"Tolerance on err v_COM = max(2 %, reference seed scatter) = {tol:.3f}.")
    (b.RESULTS / "pareto.md").write_text("\n".join(lines) + "\n")


def _plot(rows, tol, default):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5))
    for r in rows:
        bad = r["max_overlap"] > OVERLAP_OK
        c = "tab:red" if r["is_reference"] else ("tab:green" if r["is_default"] else ("0.6" if bad else "tab:blue"))
        ax.scatter(r["cpu_s"], max(r["err_vcom"], 1e-4), color=c, marker="x" if bad else "o", zorder=3)
        ax.annotate(r["setting"] + (" (error 0 by definition)" if r["is_reference"] else ""), (r["cpu_s"], max(r["err_vcom"], 1e-4)), fontsize=6, xytext=(3, 2),
                    textcoords="offset points")
    front = sorted((r for r in rows if r["on_front"]), key=lambda r: r["cpu_s"])
    ax.plot([r["cpu_s"] for r in front], [max(r["err_vcom"], 1e-4) for r in front], "k-", lw=0.8, label="Pareto front")
    ax.axhline(tol, color="tab:red", ls="--", lw=0.8, label=f"max(2 %, ref. seed scatter) = {tol:.3f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU time of one case (settle + 8 s of flow) [s]")
    ax.set_ylabel("relative L2 error of v_COM(t) vs paper fidelity")
    ax.set_title("h = 24 d, 20 deg; x = fails max overlap 0.05 d; green = default, red = reference", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(b.RESULTS / "pareto.png", dpi=130)


if __name__ == "__main__":
    main()
