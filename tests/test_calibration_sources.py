"""The calibration the theory uses (analysis.science.calibration.sources): config key, the tangent of
the saturating law with its covariance, the slip laws refitted with the plane-shear mu(I)."""
import copy
import json
import math

import numpy as np
import pytest

import theory
from analysis.scenes import ConfigError, validate_config
from analysis.science.calibration import sources
from analysis.science.models import load_models, saturating_form
from theory.saturating import SaturatingLaw

SAT = {"mu_s": 0.26, "mu_2": 0.64, "I0": 0.23}
SAT_COV = np.array([[8e-7, 6e-6, 8e-6], [6e-6, 3e-4, 3e-4], [8e-6, 3e-4, 3.4e-4]])


def shear_file():
    return {"chosen": "saturating", "I_ref": 0.08, "delta_aic": 300.0, "I_range_measured": [3e-4, 0.3],
            "forms": {"linear": {"fit": {"mu0": 0.27, "beta": 0.8}, "fit_cov": [[5e-7, -3e-6], [-3e-6, 1e-4]]},
                      "saturating": {"fit": dict(SAT), "fit_cov": SAT_COV.tolist()}},
            "phi_linear": {"params": {"phi_max": 0.81, "a": 0.25}, "stderr": {"phi_max": 1e-4, "a": 3e-3}}}


S_TRUE, LAM_TRUE = 2.5, 0.1


def incline_file(rh_for_slip: theory.Rheology, law="constant"):
    """Steady groups whose slip velocity is the theory's for ``rh_for_slip`` with ell = S_TRUE d (or LAM_TRUE h)."""
    d, g = 0.1, 9.81
    groups = []
    for h_d, th in ((24, 17.0), (24, 21.0), (48, 17.0), (48, 19.0)):
        mass_h = h_d * d * 0.8
        hf = mass_h / rh_for_slip.nu
        s = S_TRUE if law == "constant" else LAM_TRUE * hf / d
        rh = theory.Rheology(mu0=rh_for_slip.mu0, beta=rh_for_slip.beta, nu=rh_for_slip.nu, slip_length_d=s)
        u = float(theory.basal_slip_velocity(hf, d, th, rh, g))
        groups.append({"group": f"h{h_d}_theta{th:g}", "h_d": float(h_d), "theta": th, "in_fit": True,
                       "mass_h_mean": mass_h, "u_app_mean": u, "u_app_sigma": 0.02 * u,
                       "u_first_mean": 0.5 * u, "u_first_sigma": 0.02 * u})
    paper = {"parameters": ["mu0", "beta", "nu"], "mu0": 0.2677, "beta": 0.934, "nu": 0.79,
             "cov": np.diag([9e-6, 1e-3, 2e-5]).tolist()}
    return {"mu0": 0.2677, "beta": 0.934, "nu": 0.79, "models": {"paper": paper}, "groups": groups,
            "settings": {"d": d, "slip_velocity": "apparent"}, "saturating": {"ok": True, **SAT},
            "figure_slip_model": "slip"}


def test_settings_defaults_and_errors_name_the_key():
    assert sources.settings(None) == sources.DEFAULTS
    for bad, key in (({"source": "dem"}, "calibration.source"), ({"form": "cubic"}, "calibration.form"),
                     ({"tangent_I": 0}, "calibration.tangent_I"), ({"colour": 1}, "calibration.colour")):
        with pytest.raises(ValueError, match=key.replace(".", r"\.")):
            sources.settings(bad)


def test_config_refuses_a_missing_shear_file(tiny_config_dict):
    cfg = copy.deepcopy(tiny_config_dict)
    cfg["calibration"] = {"source": "shear", "shear_rheology": "docs/plane_shear/no_such_file.json"}
    with pytest.raises(ConfigError, match=r"calibration\.shear_rheology: .*no_such_file"):
        validate_config(cfg)
    cfg["calibration"]["source"] = "incline"
    validate_config(cfg)  # the incline calibration needs no shear file


def test_tangent_and_its_covariance_against_sampling():
    I_t = 0.05
    p, C = sources.tangent_params(SAT, SAT_COV, I_t)
    rh = SaturatingLaw(nu=0.8, **SAT).tangent(I_t)
    assert p["mu0"] == pytest.approx(rh.mu0, rel=1e-13) and p["beta"] == pytest.approx(rh.beta, rel=1e-13)
    draws = np.random.default_rng(1).multivariate_normal([SAT["mu_s"], SAT["mu_2"], SAT["I0"]], SAT_COV, 40000)
    tang = np.array([[t.mu0, t.beta] for t in (SaturatingLaw(m, m2, i0, 0.8).tangent(I_t) for m, m2, i0 in draws)])
    emp = np.cov(tang.T)
    np.testing.assert_allclose(np.sqrt(np.diag(C)), np.sqrt(np.diag(emp)), rtol=0.03)
    assert C[0, 1] / math.sqrt(C[0, 0] * C[1, 1]) == pytest.approx(emp[0, 1] / math.sqrt(emp[0, 0] * emp[1, 1]),
                                                                   abs=0.03)


def test_shear_source_uses_plane_shear_and_refits_the_slip(tmp_path):
    sh = shear_file()
    tan = SaturatingLaw(nu=0.81 - 0.25 * 0.08, **SAT).tangent(0.08)
    inc = incline_file(tan)
    (tmp_path / "inc.json").write_text(json.dumps(inc))
    (tmp_path / "shear.json").write_text(json.dumps(sh))
    out = sources.write_theory_rheology(tmp_path / "inc.json", tmp_path / "th.json",
                                        {"shear_rheology": str(tmp_path / "shear.json")})
    assert out["calibration_source"]["form"] == "saturating"
    ms = load_models(tmp_path / "th.json")
    assert ms["paper"].params["mu0"] == pytest.approx(tan.mu0) and ms["paper"].params["nu"] == pytest.approx(0.79)
    # the slip velocities were made with ell = S_TRUE d and this mu(I): the refit finds it exactly
    assert ms["slip"].params["slip_length_d"] == pytest.approx(S_TRUE, rel=1e-9)
    assert out["incline_models"]["paper"]["mu0"] == 0.2677  # the cross-check kept
    form = saturating_form(tmp_path / "th.json")  # the other form: the linear fit
    assert form.params["mu0"] == 0.27 and form.params["beta"] == 0.8
    lin = sources.write_theory_rheology(tmp_path / "inc.json", tmp_path / "lin.json",
                                        {"form": "linear", "shear_rheology": str(tmp_path / "shear.json")})
    assert lin["mu0"] == 0.27 and lin["mu0_err"] == pytest.approx(math.sqrt(5e-7))
    assert lin["models"]["slip"]["slip_length_d"] != pytest.approx(S_TRUE, rel=1e-3)  # another mu(I), another ell


def test_proportional_slip_is_chosen_when_the_data_follow_it(tmp_path):
    tan = SaturatingLaw(nu=0.79, **SAT).tangent(0.08)
    inc = incline_file(tan, law="proportional")
    out = sources.theory_rheology(inc, {}, shear_file())
    assert out["figure_slip_model"] == "slip_proportional"
    assert out["models"]["slip_proportional"]["slip_ratio"] == pytest.approx(LAM_TRUE, rel=1e-9)


def test_incline_source_is_the_incline_file():
    inc = incline_file(theory.Rheology(mu0=0.2677, beta=0.934, nu=0.79))
    out = sources.theory_rheology(inc, {"source": "incline"})
    assert out["models"] == inc["models"] and out["calibration_source"]["source"] == "incline"
