"""The slip law of the figures chosen by held-out prediction (analysis.science.slip_choice): synthetic
plateaus of a known law (a constant slip length) tell it from a proportional law that agrees with it at
one thickness only; the reverse fit recovers the true slip length."""
from __future__ import annotations

import json

import numpy as np
import pytest
import theory

from analysis.science import slip_choice
from analysis.science.models import SLIP, SLIP_PROP, Model
from make_fixtures import D, G, NU_SETTLED, TRUE_SLIP, TRUE_SLIP_D, acceleration_case, flowing_h, settled_h

P3 = {"mu0": TRUE_SLIP.mu0, "beta": TRUE_SLIP.beta, "nu": TRUE_SLIP.nu}
COV = np.diag([1e-6, 1e-5, 1e-6, 1e-4])


def _models():
    """The true constant slip length and a proportional law equal to it at 24 d (lambda = ell / h_flow(24 d))."""
    lam = TRUE_SLIP_D * D / flowing_h(settled_h(24), TRUE_SLIP)
    return {SLIP: Model(SLIP, {**P3, "slip_length_d": TRUE_SLIP_D}, COV),
            SLIP_PROP: Model(SLIP_PROP, {**P3, "slip_ratio": lam}, COV)}


def _plateau_cases():
    # each run long enough to sit on its plateau over its last quarter (T of 96 d is ~45 s here)
    return [acceleration_case(h, seed=s, duration=dur, noise=0.002, rng=np.random.default_rng(10 * h + s))
            for h, dur in ((24, 60.0), (48, 150.0), (96, 400.0)) for s in (1, 2, 3)]


def _steady(h_d, theta):
    mass_h = settled_h(h_d) * NU_SETTLED
    v = float(theory.steady_com_velocity(mass_h / TRUE_SLIP.nu, D, theta, TRUE_SLIP, G))
    return {"group": f"h{h_d}_theta{theta:g}", "h_d": h_d, "theta": theta, "in_fit": True, "n_seeds": 1,
            "mass_h_mean": mass_h, "v_com_final_mean": v, "v_com_final_sigma": 0.01 * v}


def test_the_law_of_the_data_is_chosen_on_plateaus_it_was_not_fitted_to():
    fig3 = slip_choice.plateaus(_plateau_cases())
    assert [r["h_d"] for r in fig3] == [24, 48, 96] and all(r["n"] == 3 for r in fig3)
    steady = slip_choice.steady_flows({"settings": {"d": D, "g": G},
                                       "groups": [_steady(30, 18.0), _steady(40, 19.0)]})
    ch = slip_choice.choose(_models(), fig3, steady, SLIP_PROP)
    assert ch["tested"] and ch["chosen"] == SLIP and ch["reverse_agrees"]
    fw = {r["law"]: r for r in ch["rows"] if r["direction"] == "forward"}
    assert fw[SLIP]["max_abs_err"] < 0.01 < fw[SLIP_PROP]["max_abs_err"]
    rev = {r["law"]: r for r in ch["rows"] if r["direction"] == "reverse"}
    assert rev[SLIP]["value"] == pytest.approx(TRUE_SLIP_D, abs=0.05)  # the slip length of the data, from Figure 3
    assert rev[SLIP]["max_abs_err"] < 0.01


def test_one_thickness_keeps_the_calibrations_choice():
    fig3 = slip_choice.plateaus(_plateau_cases()[:3])
    ch = slip_choice.choose(_models(), fig3, [], SLIP_PROP)
    assert not ch["tested"] and ch["chosen"] == SLIP_PROP and "not tested" in ch["reason"]


def test_figure_rheology_file(tmp_path):
    from analysis.post import h5io

    models = _models()
    src = tmp_path / "theory_rheology.json"
    src.write_text(json.dumps({"default_model": "paper", "figure_slip_model": SLIP_PROP, **P3,
                               "models": {k: m.to_json() for k, m in models.items()},
                               "settings": {"d": D, "g": G}, "groups": [_steady(30, 18.0), _steady(40, 19.0)]}))
    paths = []
    for k, (com, attrs) in enumerate(_plateau_cases()):
        p = tmp_path / f"c{k}.h5"
        h5io.write_com(p, com["time"], com["x_com"], com["v_com"], com["ke"], com["stage"], attrs)
        paths.append(p)
    out = tmp_path / "figure_rheology.json"
    ch = slip_choice.figure_rheology(src, paths, out, tmp_path / "s.csv", tmp_path / "s.md")
    j = json.loads(out.read_text())
    assert j["figure_slip_model"] == ch["chosen"] == SLIP and j["figure_slip_model_calibration"] == SLIP_PROP
    assert (tmp_path / "s.md").read_text().count("|---") <= 10
