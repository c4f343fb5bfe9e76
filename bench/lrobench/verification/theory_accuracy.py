"""Accuracy of the paper's one-mode approximations against the full series and the solver.

No LAMMPS: the analytic model of ``theory/`` only.  Writes docs/theory_accuracy.md
(rule ``theory_accuracy`` of bench/rules/verification.smk).
"""
import math
import time

import numpy as np

import theory as th

from lrobench.tables import write_text

CMD = ".venv/bin/snakemake -s bench/Snakefile --directory bench -j1 ../docs/theory_accuracy.md"


def eq11_table():
    rh = th.Rheology()
    h, d, theta = 5.0, 0.1, 35.0  # result is universal in t/T (see text)
    T = th.acceleration_time(h, d, theta, rh)
    tau = np.array([0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    t = tau * T
    one = th.com_velocity(t, h, d, theta, rh, n_modes=1)
    full = th.com_velocity(t, h, d, theta, rh, n_modes=50)
    ser = th.mode_series(h, d, theta, rh, n_modes=50)
    y = np.linspace(0, h, 401)
    vfull = ser.grid(y, t)
    v10 = th.steady_profile(y, h, d, theta, rh)[:, None] * -np.expm1(-t / T)[None, :]
    prof = np.abs(v10 - vfull).max(axis=0) / np.abs(vfull).max(axis=0)
    sol = th.solve_slope(t, h, d, theta, rh, n_nodes=800)
    chk = np.abs(sol.com / full - 1)
    rows = ["| t/T | v_COM Eq. 11 / v_inf | v_COM series (50 modes) / v_inf | rel. error Eq. 11 | "
            "max_y abs(Eq. 10 - series) / max_y v | solver vs series (COM) |",
            "|---|---|---|---|---|---|"]
    vinf = 0.6 * th.steady_velocity_scale(h, d, theta, rh)
    for i, x in enumerate(tau):
        rows.append(f"| {x:g} | {one[i] / vinf:.5f} | {full[i] / vinf:.5f} | {one[i] / full[i] - 1:+.2%} | "
                    f"{prof[i]:.2%} | {chk[i]:.1e} |")
    return "\n".join(rows)


def series_vs_solver():
    rows = ["| case | max over t/T in [0.05, 5] of max_y abs(v_solver - v_series)/max_y v |", "|---|---|"]
    cases = [
        ("h=5 m, theta=35°, sand, at rest", 5.0, 0.1, 35.0, th.Rheology(), None),
        ("h=1 m, theta=30°, mu0=0.3, beta=0.4, nu=0.6, v0 = 1.3 v_top (1 - (y/h)^2)", 1.0, 0.02, 30.0,
         th.Rheology(0.3, 0.4, 0.6), "parabola"),
        ("h=20 m, theta=40°, sand, v0 = half Bagnold", 20.0, 0.1, 40.0, th.Rheology(), "half"),
    ]
    for name, h, d, theta, rh, kind in cases:
        if kind == "half":
            v0 = lambda y, h=h, d=d, theta=theta, rh=rh: 0.5 * th.steady_profile(y, h, d, theta, rh)  # noqa: E731
        elif kind == "parabola":
            vt = th.steady_velocity_scale(h, d, theta, rh)
            v0 = lambda y, h=h, vt=vt: 1.3 * vt * (1 - (y / h) ** 2)  # noqa: E731
        else:
            v0 = None
        T = th.acceleration_time(h, d, theta, rh)
        t = T * np.array([0.05, 0.1, 0.2, 0.5, 1, 2, 5])
        out = []
        for n in (200, 400, 800):
            s = th.solve_slope(t, h, d, theta, rh, v0=v0, n_nodes=n)
            ser = th.velocity_profile(s.y[:, None], t[None, :], h, d, theta, rh, v0=v0, n_modes=50)
            out.append((np.abs(s.v - ser).max(axis=0) / np.abs(ser).max(axis=0)).max())
        rows.append(f"| {name} | N=200: {out[0]:.1e}, N=400: {out[1]:.1e}, N=800: {out[2]:.1e} "
                    f"(order {math.log2(out[1] / out[2]):.2f}) |")
    return "\n".join(rows)


def flat_rows(cases, n=(200, 400)):
    rows = ["| mu0 | theta [°] | h [m] | H_COM [m] | h/h_thr | t_s/T | solver Lbar [m] (N=400) | est. solver error | "
            "Eq. 18 [m] | Eq. 18 err | Eq. 19 [m] | Eq. 19 err |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    d = 0.1
    for mu0, theta, h, H in cases:
        rh = th.Rheology(mu0=mu0)
        vt = th.exit_surface_velocity(H, h, d, theta, rh)
        v0 = lambda y, vt=vt, h=h: vt * (1 - (y / h) ** 1.5)  # noqa: E731
        L = [th.solve_flat(v0, h, d, rh, n_nodes=k, n_steps=20 * k).L_com for k in n]
        e18 = th.flat_distance(H, h, d, theta, rh)
        e19 = th.braking_distance(th.exit_kinetic_energy(H, h, d, theta, rh), mu0)
        hthr = th.threshold_thickness(H, d, theta, rh)
        tsT = th.slope_exit_time(H, h, d, theta, rh) / th.acceleration_time(h, d, theta, rh)
        Ls = L[-1]
        rows.append(f"| {mu0:g} | {theta:g} | {h:g} | {H:g} | {h / hthr:.3g} | {tsT:.3g} | {Ls:.4g} | "
                    f"{abs(L[0] - L[1]) / 3 / Ls:.0e} | {e18:.4g} | {e18 / Ls - 1:+.1%} | {e19:.4g} | {e19 / Ls - 1:+.1%} |")
    return "\n".join(rows)


def flat_convergence():
    rh = th.Rheology(mu0=0.3)
    h, d, theta, H = 2.0, 0.1, 20.0, 50.0
    vt = th.exit_surface_velocity(H, h, d, theta, rh)
    v0 = lambda y: vt * (1 - (y / h) ** 1.5)  # noqa: E731
    rows = ["| N nodes | steps | Lbar [m] | difference to previous | ratio |", "|---|---|---|---|---|"]
    prev = dprev = None
    for k in (50, 100, 200, 400, 800):
        L = th.solve_flat(v0, h, d, rh, n_nodes=k, n_steps=20 * k).L_com
        diff = None if prev is None else L - prev
        ratio = "" if (dprev is None or diff == 0) else f"{dprev / diff:.2f}"
        rows.append(f"| {k} | {20 * k} | {L:.8f} | {'' if diff is None else f'{diff:.2e}'} | {ratio} |")
        prev, dprev = L, diff
    return "\n".join(rows)


def theory_accuracy_doc(doc, log=None) -> None:
    """Snakemake step: write the accuracy tables of the analytic theory to ``doc`` (Markdown)."""
    t0 = time.time()
    low = [(0.3, th_, h, 20.0) for th_ in (17.0, 20.0, 25.0) for h in (2.4, 4.8, 9.6)]
    sand = [(0.55, th_, h, 100.0) for th_ in (30.0, 35.0, 40.0) for h in (1.0, 10.0, 100.0)]
    k1 = th.kappa(1)[0]
    text = f"""# Accuracy of the analytic theory (`theory/`)

Regenerate with `{CMD}` (from the repository root; see bench/README.md for its cost).
All numbers below are produced by that script; nothing is typed in by hand.

Constants: kappa_1 = {k1:.10f} (first zero of J_-1/3), so the 0.98 of Eq. 20 is
9 kappa_1^2/32 = {th.eq20_prefactor():.6f} and the 1.25 of Eq. 25 is 3 kappa_1/(2 sqrt 5) = {th.eq25_prefactor():.6f}.
Worked example after Eq. 25 (H = 100 m, theta = 35°, mu0 = 0.55): v = {th.max_com_velocity(100.0, 35.0):.2f} m/s.

## 1. Eq. 11 (one mode) against the full series of Eq. 8 (slope, start from rest)

For a start from rest, v_COM / v_inf is a universal function of t/T (v_inf = (2/5) B sqrt(g) h^1.5/d):
the amplitudes b_n scale with v_inf and T_n/T = kappa_1^2/kappa_n^2, so the table holds for every h, d, theta, rheology.
"Solver vs series" checks the 50-mode series against the independent finite-volume solver (N = 800).

{eq11_table()}

Eq. 11 stays below the series at every time: the higher modes (T_n/T_1 = 0.14, 0.053, ...) decay
faster, so the true start from rest is quicker than one exponential; the relative gap decays like e^(-t/T).
The profile-level error of Eq. 10 is much larger than the COM error at early times (the one-mode profile
has the Bagnold shape at all times, the true early profile is a plug with a thin basal shear layer).

## 2. Series against the numerical solver (validation of both)

{series_vs_solver()}

(For a start from rest the scaled problem is universal in t/T and s = (y/h)^(3/4), so every at-rest case
gives the same relative numbers; the non-trivial initial profiles are the informative rows.)

## 3. Flat plane: Eqs. 18 and 19 against the solver with locking

Setup: the exit profile v_s(y) = Eq. 10 at t_s (Eq. 12) is used as the initial condition of both the
paper's Eq. 16-18 and the solver, so the table isolates the flat-plane dynamics. d = 0.1 m, g = 9.81 m/s^2,
beta = 0.5, nu = 0.55. "err" = model / solver - 1. "est. solver error" = |L(N=200) - L(N=400)|/3 / L
(Richardson estimate for second order).

**Parameter range.** The paper's DEM range theta = 17-25° lies *below* the angle of repose for
mu0 = 0.55 (atan 0.55 = 28.81°): with the sand value there is no acceleration at all (the code raises
ValueError). The paper's theory uses a friction coefficient calibrated on its DEM runs, which is not given.
The table therefore uses mu0 = 0.3 (repose 16.70°) for theta = 17-25° with the thicknesses of Figure 3
(h = 2.4-9.6 m) and H_COM = 20 m, and separately sand values mu0 = 0.55 at theta = 30-40° as in the
paper's discussion (H_COM = 100 m).

### mu0 = 0.3, theta = 17-25° (paper's DEM angles)

{flat_rows(low)}

### Sand, mu0 = 0.55, theta = 30-40°

{flat_rows(sand)}

Observations: in every case above Eq. 19 bounds the solver from above (constant deceleration mu0 g, no momentum
lost to the locked base), while Eq. 18 (one-mode decay of the whole profile, Eq. 16) underestimates it.
Both converge to the solver for h >> h_thr, where the flat-plane transient time Tbar is much longer than
the stopping time v_s/(mu0 g), i.e. the rate-dependent term hardly acts before the slide stops.

### Convergence of the flat-plane solver

Case: mu0 = 0.3, theta = 20°, h = 2 m, H_COM = 50 m; N nodes in s = (y/h)^(3/4), 20 N BDF2 steps.
A ratio of successive differences of 4 means second order (space and time refined together).

{flat_convergence()}

## Method notes

* Series: modes phi_n = (3/4) h^-1/2 kappa_n^(2/3) z^(1/3) J_-1/3(z), z = kappa_n (y/h)^(3/4), orthogonal in
  L2(0, h); b_n by Gauss-Legendre quadrature in w = (y/h)^(1/2) (64 + 12 n nodes), checked against the closed
  form b_n = -8 B sqrt(g) / (3 d kappa_n^2 J_2/3(kappa_n)) for a start from rest.
* Slope solver: vertex-centred finite volumes in s = (y/h)^(3/4), flux sqrt(y) dv/dy exact for constant flux,
  scipy solve_ivp BDF (rtol 1e-10) with the sparse tridiagonal Jacobian; second order in space (table 2).
* Flat solver: same grid, fixed-step BDF2 with lock projection (a node reaching v = 0 is locked and the
  step re-solved with it held at zero; lock time and last distance increment by linear interpolation).

(generated in {time.time() - t0:.0f} s)
"""
    write_text(doc, text)
