"""Figures 6 and 7 of Parez & Aharonov (2015) redrawn for a field table (``analysis.science.field``).

Figure 6: runout L against volume V (log-log): observations, Eq. 24, the rigid-block term
H/mu0, Scheidegger's (1973) volume regression, and the paper's 2 R_f(V) line.
Figure 7: Heim's ratio H/L against V: observations against the same models.

Each function takes arrays (H, L [m], V [m^3]) and an output path, writes the figure with
the Agg backend, and returns its caption (also written to ``caption_path`` if given).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FormatStrFormatter  # noqa: E402

import theory  # noqa: E402

from . import field  # noqa: E402

_OBS = dict(marker="s", ls="none", color="k", ms=5, label="observed")
_EQ24 = dict(marker="o", ls="none", mfc="none", mec="tab:red", ms=7, mew=1.2)
_RIGID = dict(marker="^", ls="none", mfc="none", mec="tab:blue", ms=5)
_SCHEID = dict(marker="x", ls="none", color="tab:green", ms=5)


def _arrays(H, L, V):
    H, L, V = (np.asarray(a, dtype=float) for a in (H, L, V))
    if not (H.shape == L.shape == V.shape) or H.ndim != 1 or H.size == 0:
        raise ValueError(f"H, L, V must be 1-D arrays of one length, got shapes {H.shape}, {L.shape}, {V.shape}")
    for name, a in (("H", H), ("L", L), ("V", V)):
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ValueError(f"{name} must be finite and > 0")
    return H, L, V


def _volume_grid(V, n=200):
    lo, hi = np.log10(V.min()) - 0.3, np.log10(V.max()) + 0.3
    return np.logspace(lo, hi, n)


def _save(fig, out_path, caption, caption_path):
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    plt.close(fig)
    if caption_path is not None:
        Path(caption_path).write_text(caption + "\n", encoding="utf-8")
    return caption


def fig6_caption(n, mu0=field.DEFAULT_MU0, alpha_thr=field.DEFAULT_ALPHA_THR, medians=None) -> str:
    s = (
        f"Figure 6 (after Parez & Aharonov 2015): runout L against volume V for {n} Canadian rock "
        "avalanches. Filled squares: observed. Open circles: Eq. 24, L = H/mu0 + R_f(V), with the "
        f"observed H and V of each event (mu0 = {mu0:g}, alpha_thr = {alpha_thr:g} deg). Triangles: "
        "the rigid-block term H/mu0 alone. Crosses: Scheidegger's (1973) regression "
        "log10(H/L) = 0.62419 - 0.15666 log10 V applied to the observed H. Solid line: 2 R_f(V) "
        "(Eq. 22), the total spread of a collapsed granular cone."
    )
    if medians:
        s += " Median predicted/observed L: " + ", ".join(f"{k} {v:.2f}" for k, v in medians.items()) + "."
    return s + " Data: Mitchell, McDougall et al., Landslides (2020), PRE-RA repository (GPL-3.0)."


def fig7_caption(n, mu0=field.DEFAULT_MU0, alpha_thr=field.DEFAULT_ALPHA_THR) -> str:
    return (
        f"Figure 7 (after Parez & Aharonov 2015): Heim's ratio H/L against volume V for {n} Canadian "
        "rock avalanches. Filled squares: observed. Open circles: Eq. 24 with the observed H and V "
        f"(mu0 = {mu0:g}, alpha_thr = {alpha_thr:g} deg). Dashed line: rigid block, H/L = mu0. "
        "Dash-dotted line: Scheidegger (1973), H/L = 10^(0.62419 - 0.15666 log10 V). "
        "Data: Mitchell, McDougall et al., Landslides (2020), PRE-RA repository (GPL-3.0)."
    )


def plot_fig6(H, L, V, out_path, mu0=field.DEFAULT_MU0, alpha_thr=field.DEFAULT_ALPHA_THR,
              caption_path=None) -> str:
    """Figure 6: L against V (log-log) with the three models and 2 R_f(V); returns the caption."""
    H, L, V = _arrays(H, L, V)
    pred = field.predict_runouts(H, V, mu0, alpha_thr)
    Vg = _volume_grid(V)
    fig, ax = plt.subplots(figsize=(6.0, 4.5), constrained_layout=True)
    ax.plot(V, L, **_OBS)
    ax.plot(V, pred["eq24"], label=r"Eq. 24: $H/\mu_0 + R_f(V)$", **_EQ24)
    ax.plot(V, pred["rigid_block"], label=r"rigid block: $H/\mu_0$", **_RIGID)
    ax.plot(V, pred["scheidegger"], label="Scheidegger (1973)", **_SCHEID)
    ax.plot(Vg, 2.0 * np.asarray(theory.spread_length(Vg, alpha_thr)), "k-", lw=1.2, label=r"$2R_f(V)$, Eq. 22")
    ax.set(xscale="log", yscale="log", xlabel=r"volume $V$ [m$^3$]", ylabel=r"runout $L$ [m]",
           title=rf"Runout vs volume ($\mu_0$={mu0:g}, $\alpha_{{thr}}$={alpha_thr:g}°)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, which="major", alpha=0.3)
    medians = {m: field.model_errors(L, p).median_ratio for m, p in pred.items()}
    return _save(fig, out_path, fig6_caption(H.size, mu0, alpha_thr, medians), caption_path)


def plot_fig7(H, L, V, out_path, mu0=field.DEFAULT_MU0, alpha_thr=field.DEFAULT_ALPHA_THR,
              caption_path=None) -> str:
    """Figure 7: Heim's ratio H/L against V with Eq. 24, H/L = mu0 and Scheidegger; returns the caption."""
    H, L, V = _arrays(H, L, V)
    L24 = field.eq24_runout(H, V, mu0, alpha_thr)
    Vg = _volume_grid(V)
    fig, ax = plt.subplots(figsize=(6.0, 4.5), constrained_layout=True)
    ax.plot(V, H / L, **_OBS)
    ax.plot(V, H / L24, label=r"Eq. 24", **_EQ24)
    ax.plot(Vg, np.full_like(Vg, mu0), "--", color="tab:blue", label=rf"rigid block: $H/L=\mu_0$={mu0:g}")
    ax.plot(Vg, field.scheidegger_heim_ratio(Vg), "-.", color="tab:green", label="Scheidegger (1973)")
    ax.set(xscale="log", yscale="log", xlabel=r"volume $V$ [m$^3$]", ylabel=r"Heim's ratio $H/L$",
           title=rf"Heim's ratio vs volume ($\mu_0$={mu0:g}, $\alpha_{{thr}}$={alpha_thr:g}°)")
    ax.legend(fontsize=8, loc="lower left")
    ax.yaxis.set_major_formatter(FormatStrFormatter("%.2g"))
    ax.yaxis.set_minor_formatter(FormatStrFormatter("%.2g"))
    ax.tick_params(axis="y", which="minor", labelsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, out_path, fig7_caption(H.size, mu0, alpha_thr), caption_path)


def field_outputs(table_path, fig6_path, fig7_path, csv_path, md_path,
                  mu0=field.DEFAULT_MU0, alpha_thr=field.DEFAULT_ALPHA_THR) -> list[field.ErrorRow]:
    """Read the field table, write Figures 6-7 and the error table (CSV, Markdown); print a summary."""
    t = field.read_field_table(table_path)
    print(f"{table_path}: {len(t)} events, V = {t.V.min():.3g} .. {t.V.max():.3g} m^3; "
          f"mu0 = {mu0:g}, alpha_thr = {alpha_thr:g} deg")
    rows = field.field_error_table(t, mu0, alpha_thr)
    field.write_error_table_csv(rows, csv_path)
    field.write_error_table_markdown(rows, md_path, mu0, alpha_thr)
    print(field.error_table_markdown(rows, mu0, alpha_thr))
    print(plot_fig6(t.H, t.L, t.V, fig6_path, mu0, alpha_thr))
    print(plot_fig7(t.H, t.L, t.V, fig7_path, mu0, alpha_thr))
    return rows
