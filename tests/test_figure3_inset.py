"""Figure 3's inset: each group's DEM mean scaled by its model's own T and v_inf (the collapse)."""
import math

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.science import figure3  # noqa: E402


def _ens(t, v):
    return {"t": t, "mean": v}


def test_collapse_uses_the_slip_law_and_falls_back_to_the_papers_law():
    t = np.linspace(0.0, 12.0, 61)
    v = 2.0 * (1.0 - np.exp(-t / 3.0))
    slip = figure3.collapse_curve(_ens(t, v), {"T_slip": 3.0, "v_inf_slip": 2.0, "T": 9.0, "v_inf": 7.0}, "r")
    x, y, color, law = slip
    assert law == "slip law" and color == "r"
    np.testing.assert_allclose(x, t / 3.0)
    np.testing.assert_allclose(y, 1.0 - np.exp(-x), atol=1e-12)
    paper = figure3.collapse_curve(_ens(t, v), {"T_slip": math.nan, "v_inf_slip": math.nan, "T": 4.0, "v_inf": 2.5},
                                   "b")
    assert paper[3] == "paper's law"
    np.testing.assert_allclose(paper[0], t / 4.0)
    np.testing.assert_allclose(paper[1], v / 2.5)
    assert figure3.collapse_curve(_ens(t, v), {"T": math.nan, "v_inf": 0.0}, "k") is None


def test_inset_holds_one_line_per_group_and_the_eq11_curve():
    fig, ax = plt.subplots()
    t = np.linspace(0.0, 20.0, 101)
    curves = [figure3.collapse_curve(_ens(t, T * (1 - np.exp(-t / T))), {"T": T, "v_inf": T}, c)
              for T, c in ((2.0, "r"), (5.0, "g"), (math.nan, "b"))]
    figure3._collapse_inset(ax, curves)
    (inset,) = ax.child_axes
    assert len(inset.lines) == 3  # two groups (the third has no model) + Eq. 11
    assert inset.get_xlim() == (0.0, 8.0)  # cut at 8 T
    plt.close(fig)
