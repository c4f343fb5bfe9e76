"""Unit tests of analysis.dem.contact: LAMMPS numbers against the paper's Eq. 2 by hand."""
import dataclasses
import math

import pytest

from analysis.dem.contact import ContactModel, disk_mass
from analysis.dem.restitution import template_environment

E, NU, RHO, D = 1.31e10, 0.235, 2500.0, 0.1


def lammps_hertz_force(p, r1, r2, xi):
    """LAMMPS hertz/material elastic force: 4/3 mix_stiffnessE * a * delta."""
    e_mix = 1.0 / (2.0 * (1.0 - p["poisson"] ** 2) / p["E"])
    return 4.0 / 3.0 * e_mix * math.sqrt(r1 * r2 / (r1 + r2) * xi) * xi


@pytest.mark.parametrize("r1,r2,xi", [(0.05, 0.05, 1e-4), (0.04, 0.06, 3e-5), (0.06, 0.06, 1e-3)])
def test_normal_elastic_term_equals_paper(r1, r2, xi):
    p = ContactModel().lammps_params(D)
    r_ij = 2.0 * r1 * r2 / (r1 + r2)                     # harmonic mean of the radii
    paper = math.sqrt(2.0) * E / (3.0 * (1.0 - NU**2)) * math.sqrt(r_ij * xi) * xi
    assert lammps_hertz_force(p, r1, r2, xi) == pytest.approx(paper, rel=1e-12)
    assert p["Kn"] * math.sqrt(r1 * r2 / (r1 + r2) * xi) * xi == pytest.approx(paper, rel=1e-12)


def test_viscoelastic_damping_equals_paper_for_mean_grains():
    p = ContactModel().lammps_params(D)
    gamma_phys = 0.8 * D * math.sqrt(RHO * E)
    assert p["gamma_phys"] == pytest.approx(gamma_phys)
    assert gamma_phys == pytest.approx(4.5782e5, rel=1e-4)
    m_eff = disk_mass(D, RHO) / 2.0
    assert m_eff == pytest.approx(RHO * math.pi * D**2 / 8.0)
    r, xi, xidot = D / 2, 2e-4, 0.7
    paper = gamma_phys * math.sqrt(r * xi) * xidot                     # R_ij = r
    lammps = p["damp"] * m_eff * math.sqrt(r / 2 * xi) * xidot           # eta*meff*a*vn
    assert lammps == pytest.approx(paper, rel=1e-12)
    assert p["damp"] == pytest.approx(6.5949e4, rel=1e-4)
    assert p["damping"] == "viscoelastic" and p["gamma_n"] == p["damp"]


def test_tangential_paper_is_twice_mindlin_default():
    r1, r2, xi, ds = 0.04, 0.06, 5e-5, 1e-6
    a = math.sqrt(r1 * r2 / (r1 + r2) * xi)
    r_ij = 2 * r1 * r2 / (r1 + r2)
    paper = 2 * math.sqrt(2) * E / ((2 - NU) * (1 + NU)) * math.sqrt(r_ij * xi) * ds
    p = ContactModel().lammps_params(D)
    assert p["kt"] * a * ds == pytest.approx(paper, rel=1e-12)
    assert p["x_gamma_t"] == 0.0 and p["mu"] == 0.5
    m = ContactModel(tangential_stiffness="mindlin")
    assert m.lammps_params(D)["kt"] == "NULL"
    g_eff = 1.0 / (2 * 2 * (2 - NU) * (1 + NU) / E)                   # mix_stiffnessG
    assert 8 * g_eff == pytest.approx(m.kt_mindlin, rel=1e-12)
    assert m.kt_mindlin * a * ds == pytest.approx(paper / 2, rel=1e-12)
    assert m.lammps_params(D)["Kt"] == pytest.approx(m.kt_mindlin)


def test_coeff_restitution_params():
    p = ContactModel(damping="coeff_restitution", restitution=0.8).lammps_params(D)
    assert p["damping"] == "coeff_restitution" and p["damp"] == 0.8
    with pytest.raises(ValueError, match="gran/hertz/history"):
        ContactModel(damping="coeff_restitution", restitution=0.8).lammps_params(
            D, pair_style="gran/hertz/history")


def test_params_are_plain_and_render():
    p = ContactModel().lammps_params(D)
    assert all(isinstance(v, (int, float, str)) for v in p.values())
    env = template_environment()
    text = env.get_template("contact.lmp").render(contact=p)
    commands = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    assert commands[0].split() == ["pair_style", "granular"]
    joined = " ".join(commands).replace("&", " ")
    assert f"hertz/material {E!r} {p['damp']!r} {NU!r}" in " ".join(joined.split())
    assert "damping viscoelastic" in joined and "tangential mindlin" in joined
    classic = env.get_template("contact.lmp").render(
        contact=ContactModel().lammps_params(D, pair_style="gran/hertz/history"))
    assert "pair_style      gran/hertz/history" in classic and "{{" not in classic


def test_time_steps():
    c = ContactModel()
    assert c.paper_time_step(D) == pytest.approx(0.1 * D * math.sqrt(RHO / E))
    assert c.paper_time_step(D) == pytest.approx(4.3685e-6, rel=1e-4)
    g = E / (2 * (1 + NU))
    assert c.rayleigh_time_step(0.08) == pytest.approx(
        math.pi * 0.04 * math.sqrt(RHO / g) / (0.1631 * NU + 0.8766))
    assert c.paper_time_step(D) < 0.1 * c.rayleigh_time_step(0.8 * D)


def test_hertz_collision_time_against_ode():
    from scipy.integrate import solve_ivp
    c = ContactModel()
    m_eff = disk_mass(D, RHO) / 2
    k = c.kn * math.sqrt(D / 4)
    for v in (0.01, 1.0, 10.0):
        hit = lambda t, y: y[0]
        hit.terminal, hit.direction = True, -1
        sol = solve_ivp(lambda t, y: [y[1], -k / m_eff * max(y[0], 0) ** 1.5], (0, 1),
                        [0.0, v], events=hit, rtol=1e-10, atol=1e-14, max_step=1e-5)
        assert sol.t_events[0][0] == pytest.approx(c.hertz_collision_time(v, D), rel=1e-4)
    # t_c ~ v^(-1/5)
    assert c.hertz_collision_time(1.0, D) / c.hertz_collision_time(32.0, D) == pytest.approx(2.0)


def test_dissipative_time_scales_with_mass():
    c = ContactModel()
    a_ref = c.dissipative_time(D)
    assert a_ref == pytest.approx(3 * (1 - NU**2) * c.gamma_phys(D) / (math.sqrt(2) * E))
    assert c.dissipative_time(D, 1.2 * D) / a_ref == pytest.approx(1.44)
    assert c.dissipative_time(D, 0.8 * D) / a_ref == pytest.approx(0.64)


@pytest.mark.parametrize("kwargs,field", [
    ({"E": 0.0}, "E"), ({"E": float("nan")}, "E"), ({"poisson": 0.5}, "poisson"),
    ({"rho_p": -1.0}, "rho_p"), ({"mu_gg": -0.1}, "mu_gg"), ({"damping": "tsuji"}, "damping"),
    ({"gamma": -0.8}, "gamma"), ({"damping": "coeff_restitution"}, "restitution"),
    ({"damping": "coeff_restitution", "restitution": 1.5}, "restitution"),
    ({"restitution": 0.0}, "restitution"), ({"tangential_stiffness": "none"}, "tangential_stiffness"),
    ({"E": "1e10"}, "E"),
])
def test_validation_errors(kwargs, field):
    with pytest.raises(ValueError, match=rf"^{field} "):
        ContactModel(**kwargs)


def test_bad_lammps_params_arguments():
    with pytest.raises(ValueError, match="d_mean"):
        ContactModel().lammps_params(0.0)
    with pytest.raises(ValueError, match="pair_style"):
        ContactModel().lammps_params(D, pair_style="gran/hooke")
    with pytest.raises(ValueError, match="v_impact"):
        ContactModel().hertz_collision_time(0.0, D)


def test_frozen():
    c = ContactModel()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.E = 1.0
