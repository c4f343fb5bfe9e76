"""Fidelity comparisons: the same cases run at two time steps, paired by seed.

A case of one scene and the case of the same key (the swept parameters but the seed) and the
same seed in another scene start from the same initial lattice and diameters (the packings are
deterministic in the seed); each is settled and run in its own deck at its own time step ``dt``.
Every two scenes of different ``dt`` holding cases of one key form a *pair set*: its n pairs
(one per seed found in both) give the paired differences

    delta_i = x_i(fine) - x_i(coarse),   fine = the smaller dt,

and the table reports their mean with the 95 % Student-t interval over the n pairs,
mean +- t_{0.975, n-1} std(delta, ddof=1) / sqrt(n) (:func:`analysis.science.ensemble.mean_sem`;
n counts the pairs where both values are finite), the mean relative to the coarse mean in %, and a
verdict: "resolved" when the interval excludes 0, else "not resolved (resolution X)", X the
interval's half-width -- a difference below X is not measured by these pairs, which does not make
it 0.  Used by the column collapse (:func:`analysis.science.spreading.fidelity_comparison`) and the
finite slide (:mod:`analysis.science.slide_fidelity`).
"""
from __future__ import annotations

import csv
import math

from analysis.post.atomic import atomic_path
from analysis.science.ensemble import mean_sem, t_quantile
from analysis.science.tables import plus_minus, write_table

CSV_TAIL = ("fine", "coarse", "n_pairs", "dt_fine", "dt_coarse", "quantity", "label", "n", "t", "fine_mean",
            "coarse_mean", "diff", "diff_ci", "diff_rel_pct", "diff_rel_pct_ci", "verdict")
MD_COLUMNS = ("pair set", "scenes (fine − coarse)", "n", "dt fine / coarse [s]", "quantity", "coarse mean",
              "fine − coarse", "relative [%]", "verdict")
NO_PAIRS = "no pairs"


def _value(row: dict, q: str) -> float:
    v = row.get(q)
    try:
        return math.nan if v is None else float(v)
    except (TypeError, ValueError):
        return math.nan


def paired_comparison(rows: list[dict], keys, quantities, seed: str = "seed", step: str = "dt") -> list[dict]:
    """Pair sets of ``rows`` (one dict per case, with ``scene``, ``seed``, ``dt``, the ``keys`` and the
    ``quantities``): cases of the same ``keys`` values and seed at two time steps, paired by seed
    (module docstring).  One row per (key values, fine scene, coarse scene): the keys, ``fine``,
    ``coarse`` (scenes), ``n_pairs``, ``dt_fine``, ``dt_coarse`` and for each quantity q:
    ``q_diff`` (mean of fine minus coarse), ``q_diff_ci`` (95 % t half-width), ``q_n`` (pairs with
    both values finite), ``q_fine_mean``, ``q_coarse_mean`` (over those pairs), ``q_diff_rel_pct`` and
    ``q_diff_rel_pct_ci`` (the difference and its half-width over the coarse mean, in %)."""
    keys = tuple(keys)
    by: dict[tuple, list[dict]] = {}
    for r in rows:
        by.setdefault(tuple(float(r[k]) for k in keys) + (int(r[seed]),), []).append(r)
    pairs: dict[tuple, list[tuple[dict, dict]]] = {}
    for key, rs in by.items():
        for fine in rs:
            for coarse in rs:
                if float(fine[step]) < float(coarse[step]):
                    pairs.setdefault(key[:-1] + (fine["scene"], coarse["scene"]), []).append((fine, coarse))
    out = []
    for key, ps in sorted(pairs.items()):
        row = dict(zip(keys, key[:-2]))
        row.update(fine=key[-2], coarse=key[-1], n_pairs=len(ps), dt_fine=float(ps[0][0][step]),
                   dt_coarse=float(ps[0][1][step]))
        for q in quantities:
            both = [(_value(f, q), _value(c, q)) for f, c in ps]
            both = [(f, c) for f, c in both if math.isfinite(f) and math.isfinite(c)]
            s = mean_sem([f - c for f, c in both])
            fm = mean_sem([f for f, _c in both])["mean"]
            cm = mean_sem([c for _f, c in both])["mean"]
            ok = math.isfinite(cm) and cm != 0
            row.update({f"{q}_diff": s["mean"], f"{q}_diff_ci": s["ci"], f"{q}_n": s["n"], f"{q}_fine_mean": fm,
                        f"{q}_coarse_mean": cm,
                        f"{q}_diff_rel_pct": 100.0 * s["mean"] / cm if ok else math.nan,
                        f"{q}_diff_rel_pct_ci": 100.0 * s["ci"] / abs(cm) if ok else math.nan})
        out.append(row)
    return out


def verdict(diff: float, half: float, n: int) -> str:
    """'resolved' when diff +- half excludes 0, else 'not resolved (...)': the resolution (the
    interval's half-width), or why there is none; never a claim that the difference is 0."""
    if n == 0 or not math.isfinite(diff):
        return "not resolved (no pair with both values)"
    if n < 2 or not math.isfinite(half):
        return "not resolved (one pair: no interval)"
    if abs(diff) > half:
        return "resolved"
    if half == 0:
        return "not resolved (the same value in every pair)"
    return f"not resolved (resolution {half:.2g})"


def table_rows(comparisons: list[dict], keys, quantities: dict) -> list[dict]:
    """One row per (pair set, quantity) of :func:`paired_comparison`'s rows (``quantities``: name -> label)."""
    out = []
    for c in comparisons:
        for q, label in quantities.items():
            n = int(c[f"{q}_n"])
            out.append({**{k: c[k] for k in keys}, **{k: c[k] for k in CSV_TAIL[:5]}, "quantity": q, "label": label,
                        "n": n, "t": t_quantile(n - 1), "fine_mean": c[f"{q}_fine_mean"],
                        "coarse_mean": c[f"{q}_coarse_mean"], "diff": c[f"{q}_diff"], "diff_ci": c[f"{q}_diff_ci"],
                        "diff_rel_pct": c[f"{q}_diff_rel_pct"], "diff_rel_pct_ci": c[f"{q}_diff_rel_pct_ci"],
                        "verdict": verdict(c[f"{q}_diff"], c[f"{q}_diff_ci"], n)})
    return out


def notes(title: str) -> list[str]:
    """The Markdown notes of a fidelity table (what is paired, the interval, the verdicts)."""
    return [f"# {title}", "",
            "Paired by seed: each pair is one case (same key, same seed: the same initial lattice and diameters) "
            "run in two scenes of different time step dt; difference = fine (the smaller dt) minus coarse. "
            "fine − coarse: the mean over the n pairs ± the half-width of the 95 % Student-t interval, "
            "t_{0.975, n−1} std(differences)/√n with t for n − 1 degrees of freedom (t = 12.7, 4.30, 3.18 for "
            "n = 2, 3, 4; n counts the pairs where both values are finite); relative: that difference and its "
            "half-width over the coarse mean, in %. Verdict: 'resolved' when the interval excludes 0, else "
            "'not resolved (resolution X)', X the half-width: a difference below X is not measured by these "
            "pairs, which does not make it 0.", ""]


def write_fidelity(comparisons: list[dict], keys, quantities: dict, pair_set_label, csv_path, md_path,
                   title: str) -> None:
    """The fidelity table: every column in ``csv_path``, the reader's columns in ``md_path``.  Without
    pair sets: the CSV header and a Markdown note "no pairs", so that both files always exist.
    ``pair_set_label``: a row holding the ``keys`` -> its key as text (e.g. "θ = 30°, H = 24 d")."""
    columns = tuple(keys) + CSV_TAIL
    head = notes(title)
    rows = table_rows(comparisons, keys, quantities)
    if not rows:
        with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
            csv.writer(fh).writerow(columns)
        write_table([], md_path=md_path, md_rows=[{c: (NO_PAIRS if c == MD_COLUMNS[0] else "") for c in MD_COLUMNS}],
                    notes=head + [f"{NO_PAIRS}: no case of this config was run at two time steps.", ""])
        return
    md_rows = [{"pair set": pair_set_label(r), "scenes (fine − coarse)": f"{r['fine']} − {r['coarse']}", "n": r["n"],
                "dt fine / coarse [s]": f"{r['dt_fine']:.3g} / {r['dt_coarse']:.3g}", "quantity": r["label"],
                "coarse mean": f"{r['coarse_mean']:.4g}", "fine − coarse": plus_minus(r["diff"], r["diff_ci"]),
                "relative [%]": plus_minus(r["diff_rel_pct"], r["diff_rel_pct_ci"]), "verdict": r["verdict"]}
               for r in rows]
    write_table(rows, csv_path=csv_path, md_path=md_path, notes=head, columns=columns, md_rows=md_rows)
