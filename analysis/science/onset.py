"""The onset of flow near h_stop, as what it is: a stochastic start (the 24 d layer at 17°).

For an ensemble of seeds of one (h, theta) on the slope:

* arrest: a seed has arrested when its v_COM over the last ``LATE_SHARE`` of the run stays below
  ``V_ARREST`` [m/s]; the arrest probability p = k / n with its exact 95 % Clopper-Pearson interval
  (``arrest_probability``);
* onset time of a flowing seed: the first time v_COM reaches ``ONSET_SHARE`` of its plateau (the
  mean v_COM over the second half of the run), linearly interpolated (``onset_time``); seed mean ±
  Student-t half-width, and the order statistics (min, median, max);
* the curves compared after a time shift: each flowing seed's v_COM(t - t_on + t_on,model), with
  t_on,model the model's own time to reach the same share of its plateau, against the model's curve:
  the relative mean absolute error after the shift over [t_on,model, t_end] (``shifted_error``), so
  that a late, random start is told apart from a different acceleration once flowing;
* the solid fraction during the stall, where the scene writes profiles (``bulk_solid_fraction``):
  nu_b(t), the mean solid fraction of the bins between ``NU_TOP_D`` below the settled surface and
  ``NU_BASE_D`` above the base; per seed nu_b at the start, at the onset (flowing seeds) and at the
  end of the run, and the dilation of the stall dnu = nu_b(t_on) - nu_b(0) (a layer that must dilate
  before it flows, Pouliquen's h_stop picture) with its Student-t interval over the flowing seeds.

``make_onset`` writes the table (``fig3_onset.csv``/``.md``) and its figure (``fig3_onset.png``:
v_COM(t) of every seed on a log axis, nu_b(t), and the flowing seeds shifted to the model's onset).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from analysis.science import compare, ensemble, startup

V_ARREST = 1e-3  # m/s
LATE_SHARE = 0.2
ONSET_SHARE = 0.1
NU_TOP_D = 2.0   # bins excluded below the settled surface [d]
NU_BASE_D = 2.0  # bins excluded above the base [d]


def slope_series(com) -> tuple[np.ndarray, np.ndarray]:
    m = compare.slope_part(com)
    t = np.asarray(com["time"], float)[m]
    return t - t[0], np.asarray(com["v_com"], float)[m]


def arrested(t, v, v_arrest=V_ARREST, late_share=LATE_SHARE) -> bool:
    """True when v_COM stays below v_arrest [m/s] over the last late_share of the run."""
    late = t >= (1.0 - late_share) * t[-1]
    return bool(np.all(np.abs(v[late]) < v_arrest))


def arrest_probability(k, n, level=ensemble.LEVEL) -> dict:
    """p = k/n with the exact (Clopper-Pearson) two-sided interval [lo, hi] at ``level``."""
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return {"k": int(k), "n": int(n), "p": k / n if n else float("nan"), "lo": lo, "hi": hi}


def onset_time(t, v, share=ONSET_SHARE) -> float:
    """First time [s] v reaches ``share`` of its plateau (mean over the second half of the run)."""
    plateau = float(np.mean(v[t >= 0.5 * t[-1]]))
    return startup.half_time(t, v, 2.0 * share * plateau) if plateau > 0 else float("nan")


def shifted_error(t, v, t_model, v_model, share=ONSET_SHARE) -> dict:
    """The DEM curve shifted so that it reaches ``share`` of its plateau when the model reaches the same share
    of its own: shift [s], and rel_mae of the shifted DEM against the model over [t_on,model, t_end]."""
    t_on, t_on_m = onset_time(t, v, share), onset_time(t_model, v_model, share)
    shift = t_on - t_on_m
    if not (math.isfinite(shift)):
        return {"shift": float("nan"), "err_shifted": float("nan"), "err_unshifted": float("nan")}
    ts = t - shift
    win = (ts >= t_on_m) & (ts <= t_model[-1])
    vm = np.interp(ts[win], t_model, v_model)
    win0 = (t >= t_on_m) & (t <= t_model[-1])
    return {"shift": float(shift), "err_shifted": compare.rel_mae(v[win], vm),
            "err_unshifted": compare.rel_mae(v[win0], np.interp(t[win0], t_model, v_model))}


def bulk_solid_fraction(prof, attrs, t_start=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(t [s] from the start of the slope stage ``t_start``, nu_b(t)): the mean solid fraction of the bins
    between NU_TOP_D below the settled surface and NU_BASE_D above the base (module docstring)."""
    d, h = float(attrs["d"]), float(attrs["h"])
    y = np.asarray(prof["y"], float)
    bulk = (y >= NU_TOP_D * d) & (y <= h - NU_BASE_D * d)
    if bulk.sum() < 1:
        raise ValueError(f"no bulk bins in a {h:g} m layer (excluded {NU_TOP_D:g} d + {NU_BASE_D:g} d)")
    nu = np.atleast_2d(np.asarray(prof["solid_fraction"], float))[:, bulk]
    return np.asarray(prof["time"], float) - t_start, np.nanmean(nu, axis=1)


def stall_fractions(t_nu, nu, t_on, late_share=LATE_SHARE) -> dict:
    """nu_b at the start, at the onset time t_on (NaN for an arrested seed) and over the last ``late_share``
    of the run, and dnu = nu_b(t_on) - nu_b(start)."""
    start = float(nu[0])
    at_on = float(np.interp(t_on, t_nu, nu)) if math.isfinite(t_on) else float("nan")
    end = float(np.mean(nu[t_nu >= (1.0 - late_share) * t_nu[-1]]))
    return {"nu_start": start, "nu_onset": at_on, "nu_end": end, "dnu_stall": at_on - start}


def _case_key(attrs):
    return (str(attrs.get("scene", "")), str(attrs.get("case", "")))


def onset_table(cases, model, n_modes=compare.FULL_MODES, profiles=None) -> list[dict]:
    """One row per (scene, h, theta) group: arrest probability (Clopper-Pearson), onset times (mean ± t, min,
    median, max) of the flowing seeds, the shift and the shifted error against the model's full series, and
    where ``profiles`` ({(scene, case): profiles.h5 datasets}) has the seeds, the solid fraction of the stall
    (``stall_fractions``: nu_start, nu_onset and dnu_stall over the flowing seeds, nu_end over each kind)."""
    from analysis.science.figure_style import group_attrs

    out = []
    for g in ensemble.group(cases):
        series = [slope_series(com) for com, _ in g]
        stopped = [arrested(t, v) for t, v in series]
        flowing = [(t, v) for (t, v), s in zip(series, stopped) if not s]
        p = arrest_probability(sum(stopped), len(g))
        ga = group_attrs([a for _, a in g])
        t_end = max(t[-1] for t, _ in series)
        tm = np.linspace(0.0, t_end, 2000)
        try:
            vm = np.asarray(compare.theory_com_velocity(tm, ga, model, n_modes), float)
        except ValueError:
            vm = None
        on = [onset_time(t, v) for t, v in flowing]
        sh = [shifted_error(t, v, tm, vm) for t, v in flowing] if vm is not None else []
        s_on = ensemble.mean_sem(on)
        row = {"scene": str(ga.get("scene", "")), "group": ensemble.group_name(ga.get("case", "")),
               "h_d": float(ga["h_d"]), "theta": float(ga["theta"]), "n_seeds": len(g),
               "n_arrested": p["k"], "p_arrest": p["p"], "p_arrest_lo": p["lo"], "p_arrest_hi": p["hi"],
               "t_on_mean": s_on["mean"], "t_on_half": s_on["ci"],
               "t_on_min": float(np.min(on)) if on else float("nan"),
               "t_on_median": float(np.median(on)) if on else float("nan"),
               "t_on_max": float(np.max(on)) if on else float("nan"),
               "t_on_model": onset_time(tm, vm) if vm is not None else float("nan")}
        for k in ("shift", "err_shifted", "err_unshifted"):
            s = ensemble.mean_sem([x[k] for x in sh])
            row[f"{k}_mean"], row[f"{k}_half"] = s["mean"], s["ci"]
        row.update(_stall_columns(g, series, stopped, profiles or {}))
        out.append(row)
    return out


STALL_KEYS = ("nu_start", "nu_onset", "dnu_stall", "nu_end_flowing", "nu_end_arrested")


def _stall_columns(g, series, stopped, profiles) -> dict:
    """The solid-fraction columns of one group (``onset_table``); NaN without profiles."""
    per = {k: [] for k in STALL_KEYS}
    n_prof = 0
    for (com, a), (t, v), arrested_ in zip(g, series, stopped):
        prof = profiles.get(_case_key(a))
        if prof is None:
            continue
        t0 = float(np.asarray(com["time"], float)[compare.slope_part(com)][0])
        t_nu, nu = bulk_solid_fraction(prof, a, t0)
        f = stall_fractions(t_nu, nu, float("nan") if arrested_ else onset_time(t, v))
        n_prof += 1
        per["nu_start"].append(f["nu_start"])
        per["nu_end_arrested" if arrested_ else "nu_end_flowing"].append(f["nu_end"])
        if not arrested_:
            per["nu_onset"].append(f["nu_onset"])
            per["dnu_stall"].append(f["dnu_stall"])
    out = {"n_profiles": n_prof}
    for k, vals in per.items():
        s = ensemble.mean_sem(vals)
        out[f"{k}_mean"], out[f"{k}_half"] = s["mean"], s["ci"]
    return out


def md_rows(rows) -> list[dict]:
    """The reader's columns of fig3_onset.md (at most 10)."""
    from analysis.science.tables import plus_minus

    out = []
    for r in rows:
        out.append({"group": f"{r['scene']} {r['group']}", "n": r["n_seeds"],
                    "arrested: p [95 %]": f"{r['n_arrested']}/{r['n_seeds']}: {r['p_arrest']:.2f} "
                                          f"[{r['p_arrest_lo']:.2f}, {r['p_arrest_hi']:.2f}]",
                    "t_on DEM [s]": plus_minus(r["t_on_mean"], r["t_on_half"]),
                    "t_on median (min–max)": f"{r['t_on_median']:.3g} ({r['t_on_min']:.3g}–{r['t_on_max']:.3g})",
                    "t_on model [s]": f"{r['t_on_model']:.3g}",
                    "err shifted": plus_minus(r["err_shifted_mean"], r["err_shifted_half"]),
                    "err unshifted": plus_minus(r["err_unshifted_mean"], r["err_unshifted_half"]),
                    "ν_b start": plus_minus(r.get("nu_start_mean"), r.get("nu_start_half"), "{:.4f}"),
                    "Δν stall": plus_minus(r.get("dnu_stall_mean"), r.get("dnu_stall_half"), "{:+.4f}")})
    return out


NOTES = [
    f"Onset near h_stop (analysis.science.onset): arrested = v_COM < {V_ARREST:g} m/s over the last "
    f"{100 * LATE_SHARE:g} % of the run; p_arrest with its exact 95 % Clopper-Pearson interval; onset time t_on = "
    f"first time v_COM reaches {ONSET_SHARE:g} of its plateau; err_shifted: rel. mean abs. error against the "
    "model's full series after shifting each flowing seed to the model's onset (err_unshifted: without the shift).",
    f"ν_b: mean solid fraction of the bins {NU_TOP_D:g} d below the settled surface to {NU_BASE_D:g} d above the base "
    "(profiles.h5 snapshots); Δν stall = ν_b(t_on) − ν_b(0) over the flowing seeds; nu_end_*: over the last "
    f"{100 * LATE_SHARE:g} % of the run, flowing and arrested seeds apart; NaN: the scene writes no profiles.  "
    "'Arrested' depends on the run's length: a seed that starts after the run's end counts as arrested.",
    ensemble.T_INTERVAL_NOTE,
]


def figure(cases, model, profiles=None, n_modes=compare.FULL_MODES):
    """Three panels of one onset ensemble (module docstring); returns the figure."""
    import matplotlib.pyplot as plt

    from analysis.science.figure_style import _footer, group_attrs, provenance

    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(14.0, 4.6))
    profiles = profiles or {}
    series = [slope_series(com) for com, _ in cases]
    stopped = [arrested(t, v) for t, v in series]
    ga = group_attrs([a for _, a in cases])
    t_end = max(t[-1] for t, _ in series)
    tm = np.linspace(0.0, t_end, 2000)
    try:
        vm = np.asarray(compare.theory_com_velocity(tm, ga, model, n_modes), float)
    except ValueError:
        vm = None
    for k, ((com, a), (t, v), s) in enumerate(zip(cases, series, stopped)):
        col = "0.5" if s else plt.cm.viridis(k / max(len(cases) - 1, 1))
        lab = f"s{a.get('seed')}" + (" (arrested)" if s else "")
        ax.plot(t, np.maximum(np.abs(v), 1e-9), color=col, lw=0.9, label=lab)
        prof = profiles.get(_case_key(a))
        if prof is not None:
            t0 = float(np.asarray(com["time"], float)[compare.slope_part(com)][0])
            t_nu, nu = bulk_solid_fraction(prof, a, t0)
            bx.plot(t_nu, nu, color=col, lw=0.9)
        if not s and vm is not None:
            sh = shifted_error(t, v, tm, vm)
            if math.isfinite(sh["shift"]):
                cx.plot(t - sh["shift"], v, color=col, lw=0.9)
    if vm is not None:
        ax.plot(tm, np.maximum(vm, 1e-9), "k--", lw=1.2, label=f"model ({as_name(model)})")
        cx.plot(tm, vm, "k--", lw=1.2, label="model")
    ax.axhline(V_ARREST, color="r", lw=0.6, ls=":")
    ax.set_yscale("log")
    ax.set_ylim(1e-7, None)
    ax.set_xlabel("t on the slope [s]")
    ax.set_ylabel("|v_COM| [m/s]")
    ax.set_title(f"(a) v_COM of every seed (red: arrest level {V_ARREST:g} m/s)", fontsize=9)
    ax.legend(fontsize=6, ncol=2, loc="lower right")
    bx.set_xlabel("t on the slope [s]")
    bx.set_ylabel(r"bulk solid fraction $\nu_b$")
    bx.set_title("(b) ν_b(t) during the stall and after" if profiles else "(b) no profiles: ν_b not measured",
                 fontsize=9)
    cx.set_xlabel("t − shift [s] (each flowing seed moved to the model's onset)")
    cx.set_ylabel("v_COM [m/s]")
    cx.set_title("(c) flowing seeds after the time shift", fontsize=9)
    cx.legend(fontsize=7)
    for x in (ax, bx, cx):
        x.grid(alpha=0.3)
    fig.subplots_adjust(bottom=0.24, wspace=0.3)
    _footer(fig, provenance([a for _, a in cases]), [model], width=220)
    return fig


def as_name(model) -> str:
    return getattr(model, "name", "paper")


def make_onset(com_paths, profile_paths, rheology_path, figure_path, csv_path, md_path):
    """The onset table and figure of the onset scene (workflow rule ``onset``); the model is the figures'
    slip law (``figure_style._model_pair``)."""
    import matplotlib.pyplot as plt

    from analysis.post.h5io import read
    from analysis.science.figure_style import _model_pair
    from analysis.science.tables import write_table

    paper, slipm = _model_pair(rheology_path)
    model = slipm if slipm is not None else paper
    cases = [read(p) for p in com_paths]
    profiles = {}
    for p in profile_paths or ():
        prof, a = read(p)
        profiles[_case_key(a)] = prof
    rows = onset_table(cases, model, profiles=profiles)
    write_table(rows, csv_path, md_path, notes=NOTES + [f"Model: {model.name}."], md_rows=md_rows(rows))
    groups = ensemble.group(cases)
    fig = figure(max(groups, key=len), model, profiles)
    fig.savefig(figure_path, dpi=150)
    plt.close(fig)
    return rows



def main(argv=None) -> int:
    """``python -m analysis.science.onset ONSET_DIR RHEOLOGY_JSON FIGURE CSV MD``: the onset table and
    figure from the com.h5 (and profiles.h5) of every case folder in ONSET_DIR (e.g. results/onset),
    outside the workflow (rule ``onset`` does the same with the figures' calibration)."""
    import argparse
    from pathlib import Path

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("onset_dir", type=Path)
    ap.add_argument("rheology", type=Path)
    ap.add_argument("figure", type=Path)
    ap.add_argument("csv", type=Path)
    ap.add_argument("md", type=Path)
    a = ap.parse_args(argv)
    com = sorted(a.onset_dir.glob("*/com.h5"))
    if not com:
        raise SystemExit(f"{a.onset_dir}: no */com.h5 (run the onset scene first)")
    profiles = [p.with_name("profiles.h5") for p in com if p.with_name("profiles.h5").exists()]
    for r in make_onset([str(p) for p in com], [str(p) for p in profiles], str(a.rheology), str(a.figure),
                        str(a.csv), str(a.md)):
        print(r)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
