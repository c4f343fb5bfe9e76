"""Depth-resolved numerical solver of the 1-D momentum balance (Eqs. 3 + 6, linear mu(I)).

Independent of the Bessel series: no Bessel function or kappa_n is used here.

    dv/dt = a + D d/dy( sqrt(y) dv/dy ),   a = g (sin th - mu0 cos th),  D = beta d sqrt(g cos th / nu),
    sqrt(y) dv/dy = 0 at y = 0 (free surface),  v = 0 at y = h (rough base),
    or, with basal slip (Rheology.slip_length_d > 0, ell = slip_length_d d), the Navier condition
    v(h) + ell dv/dy(h) = 0 (u_base = ell * shear rate; slope only).

Discretisation (method of lines, vertex-centred finite volumes):
  * stretched coordinate s = (y/h)^{3/4} (the Bessel modes oscillate uniformly in s and the
    solution is smooth in s), nodes s_j = j/N, j = 0..N, v_N = 0;
  * control volumes [s_{j-1/2}, s_{j+1/2}] carry their exact depth extent in y, so the
    scheme conserves momentum;
  * face flux F = sqrt(y) dv/dy = (v_{j+1} - v_j) / (2 (sqrt(y_{j+1}) - sqrt(y_j))), exact for
    locally constant flux, and F = 0 at the surface face;
  * basal slip: the base node is an unknown too, with the half volume [y_{N-1/2}, h] and the
    base-face flux F(h) = sqrt(h) dv/dy(h) = -sqrt(h) v_N / ell from the Navier condition.
  Spatial order: 2 (measured, see tests and docs/theory_accuracy.md).

Slope (``solve_slope``): scipy.integrate.solve_ivp, implicit BDF with the constant sparse
tridiagonal Jacobian; time error controlled by rtol/atol.

Flat plane with locking (``solve_flat``): theta = 0, a = -mu0 g on moving material only; a node
whose velocity reaches 0 locks (v = 0 for ever).  Fixed-step BDF2 (backward-Euler start) with a
per-step projection: nodes that would cross zero in a step are locked and the step is
re-solved with them held at zero; their lock time and last distance increment come from linear
interpolation inside the step.  Order: 2 in space, between 1 and 2 in time at lock events
(measured convergence is reported in docs/theory_accuracy.md).
Units SI; y depth below the free surface [m]; t [s]; v [m/s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate, linalg, sparse

from . import _checks as ck
from .rheology import Rheology, check_rheology, diffusivity, require_no_slip


@dataclass(frozen=True)
class Grid:
    """Vertex-centred grid: nodes y (N+1,) including the base; vol (N,) control volumes [m]."""

    h: float
    y: np.ndarray
    vol: np.ndarray
    lower: np.ndarray  # coefficient of v_{j-1} in (F_{j+1/2}-F_{j-1/2}) per node (N,)
    upper: np.ndarray  # coefficient of v_{j+1}
    diag: np.ndarray


def make_grid(h, n_nodes: int) -> Grid:
    h = float(ck.positive("h", h))
    n = ck.n_modes("n_nodes", n_nodes)
    if n < 4:
        raise ValueError(f"n_nodes must be >= 4, got {n}")
    s = np.linspace(0.0, 1.0, n + 1)
    y = h * s ** (4.0 / 3.0)
    sf = np.concatenate(([0.0], 0.5 * (s[:-1] + s[1:])[: n - 1], [1.0]))  # faces of CVs 0..N-1
    sf[-1] = 0.5 * (s[n - 1] + s[n])
    yf = h * sf ** (4.0 / 3.0)
    vol = np.diff(yf)  # CV j spans [yf_j, yf_{j+1}]
    rq = np.sqrt(y)
    cond = 1.0 / (2.0 * np.diff(rq))  # face j+1/2 conductance, j = 0..N-1
    upper = cond.copy()  # F_{j+1/2} = cond_j (v_{j+1} - v_j)
    lower = np.concatenate(([0.0], cond[:-1]))
    diag = -(upper + lower)
    return Grid(h=h, y=y, vol=vol, lower=lower, upper=upper, diag=diag)


def _jacobian(grid: Grid, D: float) -> sparse.csc_matrix:
    """D (dF/dy) on the nodes 0..N-1 with v_N = 0 (no slip)."""
    n = len(grid.vol)
    sc = D / grid.vol
    return sparse.diags(
        [(grid.lower * sc)[1:], grid.diag * sc, (grid.upper * sc)[:-1]], [-1, 0, 1], shape=(n, n), format="csc"
    )


def _slip_volumes(grid: Grid) -> np.ndarray:
    """Control volumes [m] of nodes 0..N with the base half-cell [y_{N-1/2}, h] appended."""
    return np.concatenate([grid.vol, [grid.h - np.sum(grid.vol)]])


def _slip_jacobian(grid: Grid, D: float, slip_length: float) -> sparse.csc_matrix:
    """D (dF/dy) on the nodes 0..N (base included) for the Navier base v_N + ell dv/dy = 0."""
    vol = _slip_volumes(grid)
    base_cond = grid.upper[-1]  # conductance of the face between nodes N-1 and N
    lower = np.concatenate([grid.lower, [base_cond]])
    upper = grid.upper  # node j -> j+1, j = 0..N-1 (now includes the base node)
    diag = np.concatenate([grid.diag, [-(base_cond + math.sqrt(grid.h) / slip_length)]])
    sc = D / vol
    n = len(vol)
    return sparse.diags([(lower * sc)[1:], diag * sc, upper * sc[:-1]], [-1, 0, 1], shape=(n, n), format="csc")


def _initial(v0, y):
    if v0 is None:
        return np.zeros_like(y)
    if callable(v0):
        v = np.asarray(v0(y), dtype=float)
    else:
        v = np.asarray(v0, dtype=float)
    v = np.broadcast_to(v, y.shape).astype(float)
    if not np.all(np.isfinite(v)):
        raise ValueError("v0 must give finite velocities at the grid nodes")
    return v


@dataclass(frozen=True)
class SlopeSolution:
    """y (N+1,) nodes [m] incl. base; t (nt,) [s]; v (N+1, nt) [m/s]; com (nt,) depth average [m/s]."""

    y: np.ndarray
    t: np.ndarray
    v: np.ndarray
    com: np.ndarray


def solve_slope(t, h, d, theta, rh: Rheology, g=9.81, v0=None, n_nodes=400, rtol=1e-10, atol=None,
                method="BDF") -> SlopeSolution:
    """Integrate the slope flow (theta > atan(mu0)) from v0(y) (None = rest) to the times t [s].

    v0 may be a callable of depth y [m] or an array on the N+1 nodes.  With basal slip
    (rh.slip_length_d > 0) the base node moves, with the Navier condition v + ell dv/dy = 0.
    """
    rh = check_rheology(rh)
    theta = float(ck.slope_angle(theta, rh.mu0))
    g = float(ck.positive("g", g))
    tt = ck.nonnegative("t", t)
    tt = np.atleast_1d(tt).astype(float)
    if np.any(np.diff(tt) < 0):
        raise ValueError("t must be non-decreasing")
    grid = make_grid(h, n_nodes)
    D = float(diffusivity(d, theta, rh, g))
    r = math.radians(theta)
    a = g * (math.sin(r) - rh.mu0 * math.cos(r))
    if rh.has_slip:
        slip_length = rh.slip_length_d * float(d)
        J = _slip_jacobian(grid, D, slip_length)
        vol = _slip_volumes(grid)
        vinit = _initial(v0, grid.y)
        speed = a * grid.h**1.5 / D * (1.0 + slip_length / grid.h)  # steady surface speed scale
    else:
        J = _jacobian(grid, D)
        vol = grid.vol
        vinit = _initial(v0, grid.y)[:-1]
        speed = a * grid.h**1.5 / D  # steady surface speed scale ~ a h^1.5/D
    scale = max(np.max(np.abs(vinit)), speed)
    if atol is None:
        atol = 1e-12 * scale

    def rhs(_t, v):
        return J @ v + a

    sol = integrate.solve_ivp(rhs, (0.0, float(tt[-1])), vinit, method=method, t_eval=tt, jac=J,
                              rtol=rtol, atol=atol)
    if not sol.success:  # pragma: no cover
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    if rh.has_slip:
        v = sol.y
    else:
        v = np.vstack([sol.y, np.zeros((1, sol.y.shape[1]))])
    com = vol @ sol.y / grid.h
    return SlopeSolution(y=grid.y, t=sol.t, v=v, com=com)


@dataclass(frozen=True)
class FlatSolution:
    """Flat-plane run with locking.

    y (N+1,) nodes [m]; t_lock (N+1,) [s] lock time of each node (0 for the base);
    distance (N+1,) [m] distance travelled by each node; L_com [m] = (1/h) int distance dy (Eq. 18);
    t_stop [s] time the last node locked; t (nt,), v (N+1, nt) optional snapshots.
    """

    y: np.ndarray
    t_lock: np.ndarray
    distance: np.ndarray
    L_com: float
    t_stop: float
    t: np.ndarray
    v: np.ndarray


def solve_flat(v0, h, d, rh: Rheology, g=9.81, n_nodes=200, n_steps=4000, t_eval=None) -> FlatSolution:
    """Decelerate an initial profile v0(y) >= 0 on the flat plane (theta = 0) until every depth locks.

    Friction mu0 g acts on moving material only; a depth that reaches v = 0 stays locked.
    The fixed step is dt = v_max / (mu0 g) / n_steps (friction alone would stop the fastest
    depth by then; diffusion only makes it stop earlier).
    Rough (no-slip) base only: raises ValueError for rh.slip_length_d > 0.
    """
    rh = require_no_slip(rh, "solve_flat")
    g = float(ck.positive("g", g))
    n_steps = ck.n_modes("n_steps", n_steps)
    grid = make_grid(h, n_nodes)
    D = float(diffusivity(d, 0.0, rh, g))
    v = _initial(v0, grid.y)[:-1].copy()
    if np.any(v < 0):
        raise ValueError("v0 must be >= 0 on the flat plane (flow in the +x direction)")
    n = len(v)
    a = -rh.mu0 * g
    vmax = float(np.max(v))
    t_eval = None if t_eval is None else np.atleast_1d(ck.nonnegative("t_eval", t_eval)).astype(float)
    snaps = {} if t_eval is not None else None
    locked = v <= 0.0
    v[locked] = 0.0
    t_lock = np.where(locked, 0.0, np.nan)
    dist = np.zeros(n)
    if vmax <= 0:
        y = grid.y
        z = np.zeros(n + 1)
        return FlatSolution(y, z, z, 0.0, 0.0, np.zeros(0), np.zeros((n + 1, 0)))
    dt = vmax / (rh.mu0 * g) / n_steps
    sc = D / grid.vol
    lo = grid.lower * sc
    up = grid.upper * sc
    dg = grid.diag * sc

    def step(rhs_base, gamma, lock):
        # (I - gamma dt J) v = rhs_base + gamma dt a on moving nodes; identity row, rhs 0 on locked
        ab = np.zeros((3, n))
        ab[0, 1:] = -gamma * dt * up[:-1]  # a[i, i+1] stored at ab[0, i+1]
        ab[1] = 1.0 - gamma * dt * dg
        ab[2, :-1] = -gamma * dt * lo[1:]  # a[i, i-1] stored at ab[2, i-1]
        idx = np.nonzero(lock)[0]
        ab[1, idx] = 1.0
        ab[0, idx[idx < n - 1] + 1] = 0.0
        ab[2, idx[idx >= 1] - 1] = 0.0
        rhs = np.where(lock, 0.0, rhs_base + gamma * dt * a)
        return linalg.solve_banded((1, 1), ab, rhs, check_finite=False)

    t = 0.0
    v_prev = None
    k = 0
    times = [0.0]
    hist = [v.copy()] if snaps is not None else None
    max_steps = 4 * n_steps + 10
    while not np.all(locked):
        if k > max_steps:  # pragma: no cover
            raise RuntimeError("flat solver did not stop")
        if v_prev is None:
            base, gamma = v.copy(), 1.0
        else:
            base, gamma = (4.0 * v - v_prev) / 3.0, 2.0 / 3.0
        lock = locked.copy()
        v_free = None
        for _ in range(50):
            vn = step(base, gamma, lock)
            if v_free is None:
                v_free = vn
            new = (~lock) & (vn <= 0.0)
            if not np.any(new):
                break
            lock |= new
        crossing = lock & ~locked
        # distance and lock time: trapezoid; linear interpolation for nodes that locked in this step
        frac = np.ones(n)
        if np.any(crossing):
            vc = v[crossing]
            vz = v_free[crossing]  # unconstrained value -> crossing fraction
            denom = vc - vz
            frac[crossing] = np.where(denom > 0, np.clip(vc / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 1.0)
            t_lock[crossing] = t + frac[crossing] * dt
        moving = ~locked
        inc = np.where(crossing, 0.5 * v * frac * dt, 0.5 * (v + np.maximum(vn, 0.0)) * dt)
        dist[moving] += inc[moving]
        vn = np.where(lock, 0.0, vn)
        v_prev, v = v, vn
        locked = lock
        t += dt
        k += 1
        if snaps is not None:
            times.append(t)
            hist.append(v.copy())
    y = grid.y
    t_lock_full = np.concatenate([t_lock, [0.0]])
    dist_full = np.concatenate([dist, [0.0]])
    L_com = float(grid.vol @ dist / grid.h)
    t_stop = float(np.nanmax(t_lock))
    if snaps is not None:
        times = np.array(times)
        H = np.array(hist).T  # (n, nsteps+1)
        vv = np.empty((n + 1, len(t_eval)))
        for i, te in enumerate(t_eval):
            if te >= times[-1]:
                vv[:-1, i] = 0.0
            else:
                vv[:-1, i] = [np.interp(te, times, H[j]) for j in range(n)]
        vv[-1] = 0.0
        return FlatSolution(y, t_lock_full, dist_full, L_com, t_stop, t_eval, vv)
    return FlatSolution(y, t_lock_full, dist_full, L_com, t_stop, np.zeros(0), np.zeros((n + 1, 0)))
