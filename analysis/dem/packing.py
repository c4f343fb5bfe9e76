"""Initial loose packing of polydisperse disks on a glued, fixed base.

The paper (section 2.1): diameters drawn from a Gaussian with mean d and standard
deviation d, truncated to 0.8-1.2 d; a layer in random loose packing standing
on a flat base made of grains of the same properties, glued and fixed.

Here the grains start on a square lattice of pitch ``1.25 d`` (larger than the
largest diameter 1.2 d, so no two grains overlap and none touches the base),
with small random offsets and velocities, and are then sedimented by LAMMPS.
The base is one row of polydisperse disks whose centres lie on ``y = 0`` and
which touch their neighbours: the gaps between them are closed, so no grain
can pass through (the cause of "Lost atoms" in early tries).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Type numbers in the LAMMPS data file.
TYPE_FLOW = 1
TYPE_BASE = 2

DIAMETER_MIN = 0.8  # in units of the mean diameter d (paper, section 2.1)
DIAMETER_MAX = 1.2
LATTICE_PITCH = 1.25  # lattice spacing of the initial packing, in units of d

# Settled area fraction assumed to choose the number of grains for a target
# thickness; the real thickness is measured after settling (packing.json).
NU_SETTLED_GUESS = 0.80


@dataclass(frozen=True)
class Packing:
    """Initial grain positions [m], diameters [m] and types, plus the box [m]."""

    x: np.ndarray
    y: np.ndarray
    diameter: np.ndarray
    atom_type: np.ndarray
    width: float
    ylo: float
    yhi: float

    @property
    def n_flow(self) -> int:
        return int(np.count_nonzero(self.atom_type == TYPE_FLOW))

    @property
    def n_base(self) -> int:
        return int(np.count_nonzero(self.atom_type == TYPE_BASE))


def truncated_gaussian_diameters(n: int, d: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` diameters [m]: Gaussian (mean d, std d) truncated to [0.8 d, 1.2 d].

    Rejection sampling: about 16 % of the Gaussian mass lies in the window, so
    draws are made in batches until enough are accepted.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    if not d > 0:
        raise ValueError(f"d must be > 0 m, got {d}")
    out = np.empty(0)
    while out.size < n:
        draw = rng.normal(loc=d, scale=d, size=max(8 * (n - out.size), 64))
        keep = draw[(draw >= DIAMETER_MIN * d) & (draw <= DIAMETER_MAX * d)]
        out = np.concatenate([out, keep])
    return out[:n]


def mean_disk_area(d: float) -> float:
    """Mean area [m^2] of one disk under the truncated Gaussian (numerical)."""
    s = np.linspace(DIAMETER_MIN, DIAMETER_MAX, 2001)
    w = np.exp(-0.5 * (s - 1.0) ** 2)  # std = mean = 1 in units of d
    return float(math.pi / 4 * d**2 * np.sum(w * s**2) / np.sum(w))


def grains_for_thickness(h: float, width: float, d: float, nu: float = NU_SETTLED_GUESS) -> int:
    """Number of flowing grains whose settled layer is about ``h`` thick."""
    return max(1, int(round(nu * h * width / mean_disk_area(d))))


def base_row(width: float, d: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """x [m] and diameters [m] of a closed row of touching base disks on y = 0.

    Diameters follow the same law as the flowing grains, then are scaled by a
    common factor (within a fraction of a percent) so that the row closes on
    itself across the periodic boundary.
    """
    n = max(2, int(round(width / d)))
    diam = truncated_gaussian_diameters(n, d, rng)
    diam *= width / diam.sum()
    # centre of disk i = sum of previous diameters + its own radius
    x = np.cumsum(diam) - diam / 2
    return x, diam


def loose_packing(h_d: float, width_d: float, d: float, seed: int) -> Packing:
    """Overlap-free initial state for a layer ``h_d`` diameters thick.

    Parameters
    ----------
    h_d, width_d : target settled thickness and periodic width, in grain diameters.
    d : mean grain diameter [m].
    seed : seed of the random generator (diameters, offsets).
    """
    for name, value in (("h_d", h_d), ("width_d", width_d), ("d", d)):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value}")
    if width_d < 4:
        raise ValueError(f"width_d must be >= 4 grain diameters, got {width_d}")
    rng = np.random.default_rng(seed)
    width = width_d * d
    xb, db = base_row(width, d, rng)

    n_flow = grains_for_thickness(h_d * d, width, d)
    pitch = LATTICE_PITCH * d
    per_row = int(width // pitch)
    pitch_x = width / per_row  # >= pitch: fills the periodic width evenly
    n_rows = math.ceil(n_flow / per_row)
    diam = truncated_gaussian_diameters(n_flow, d, rng)
    # Random offsets keep grains inside their lattice cell: the free gap is
    # pitch - 1.2 d = 0.05 d, so offsets of +-0.02 d cannot create overlaps.
    jitter = 0.02 * d
    ix = np.arange(n_flow) % per_row
    iy = np.arange(n_flow) // per_row
    x = (ix + 0.5) * pitch_x + rng.uniform(-jitter, jitter, n_flow)
    # Lowest row sits clear of the base: base top <= 0.6 d, grain bottom >= y - 0.6 d.
    y = 1.3 * d + iy * pitch + rng.uniform(-jitter, jitter, n_flow)
    x = np.mod(x, width)

    ylo = -1.0 * d  # base centres on y = 0, radius <= 0.6 d
    yhi = y.max() + 2.0 * d
    return Packing(
        x=np.concatenate([xb, x]),
        y=np.concatenate([np.zeros_like(xb), y]),
        diameter=np.concatenate([db, diam]),
        atom_type=np.concatenate([np.full(xb.size, TYPE_BASE), np.full(n_flow, TYPE_FLOW)]),
        width=width,
        ylo=ylo,
        yhi=yhi,
    )


def min_gap(p: Packing) -> float:
    """Smallest surface-to-surface gap [m] between any two grains (periodic in x).

    Negative means overlap.  Base neighbours touch (gap ~ 0) by construction.
    """
    from scipy.spatial import cKDTree

    pts = np.column_stack([np.mod(p.x, p.width), p.y - p.ylo])
    tree = cKDTree(pts, boxsize=[p.width, 1e9])
    pairs = tree.query_pairs(r=float(p.diameter.max()) * 1.01, output_type="ndarray")
    if pairs.size == 0:
        return math.inf
    dx = pts[pairs[:, 0]] - pts[pairs[:, 1]]
    dx[:, 0] -= p.width * np.round(dx[:, 0] / p.width)
    dist = np.hypot(dx[:, 0], dx[:, 1])
    return float(np.min(dist - (p.diameter[pairs[:, 0]] + p.diameter[pairs[:, 1]]) / 2))


def write_lammps_data(p: Packing, path, rho_p: float) -> None:
    """Write ``p`` as a LAMMPS data file for ``atom_style sphere`` (2-D, unit depth).

    The density column is rewritten by ``set ... density/disc`` in the deck;
    it is given here so that the file is valid on its own.
    """
    n = p.x.size
    lines = [
        "LAMMPS data file: loose packing of 2-D disks (longrunout analysis.dem.packing)",
        "",
        f"{n} atoms",
        "2 atom types",
        "",
        f"0.0 {float(p.width)!r} xlo xhi",
        f"{float(p.ylo)!r} {float(p.yhi)!r} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    for i in range(n):
        lines.append(
            f"{i + 1} {int(p.atom_type[i])} {float(p.diameter[i])!r} {float(rho_p)!r} {float(p.x[i])!r} {float(p.y[i])!r} 0.0"
        )
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
