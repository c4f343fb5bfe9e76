"""Depth profiles from per-atom dumps, as an MDAnalysis ``AnalysisBase``.

Same bins and same definitions as the in-situ ``fix ave/chunk`` profiles of
``in.flow.lmp``: bins of height ``bin_height`` from the base centre line
(lab y = 0) up to ``y_top``; a grain belongs to the bin holding its centre;
vx is mass-weighted, the solid fraction is the disk area per bin area.
"""
from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase


class DepthProfiles(AnalysisBase):
    """Mass-weighted vx [m/s] and area fraction against depth below the surface.

    Parameters
    ----------
    atomgroup : the flowing grains (``select_atoms("type 1")``) of a Universe
        opened with ``additional_columns=["radius"]`` and ``dt`` = LAMMPS step [s].
    bin_height : bin height [m].
    y_top : upper end of the bins, lab frame [m].
    ylo : lower box edge [m]: MDAnalysis shifts positions so the box starts at 0.
    y_surface : lab height of the settled free surface [m]; depth = y_surface - y.
    rho_p : grain density [kg/m^3] (unit-depth disks: m = rho_p * pi * r^2).
    """

    def __init__(self, atomgroup, bin_height, y_top, ylo, y_surface, rho_p, **kwargs):
        super().__init__(atomgroup.universe.trajectory, **kwargs)
        if not bin_height > 0:
            raise ValueError(f"bin_height must be > 0 m, got {bin_height}")
        self.atoms = atomgroup
        self.bin_height = float(bin_height)
        self.edges = np.arange(0.0, y_top + self.bin_height, self.bin_height)
        self.edges = self.edges[self.edges <= y_top + 1e-12]
        self.ylo = float(ylo)
        self.y_surface = float(y_surface)
        self.rho_p = float(rho_p)

    def _prepare(self):
        n_bins = self.edges.size - 1
        self._mass = np.zeros((self.n_frames, n_bins))
        self._momentum = np.zeros((self.n_frames, n_bins))
        self._area = np.zeros((self.n_frames, n_bins))
        self._count = np.zeros((self.n_frames, n_bins))
        self._time = np.zeros(self.n_frames)
        self._width = np.zeros(self.n_frames)

    def _single_frame(self):
        ts = self._ts
        index = self.atoms.indices
        radius = np.asarray(ts.data["radius"], float)[index]
        y_lab = self.atoms.positions[:, 1].astype(float) + self.ylo
        vx = self.atoms.velocities[:, 0].astype(float)
        area = np.pi * radius**2
        mass = self.rho_p * area
        f = self._frame_index
        self._mass[f], _ = np.histogram(y_lab, self.edges, weights=mass)
        self._momentum[f], _ = np.histogram(y_lab, self.edges, weights=mass * vx)
        self._area[f], _ = np.histogram(y_lab, self.edges, weights=area)
        self._count[f], _ = np.histogram(y_lab, self.edges)
        self._time[f] = ts.time
        self._width[f] = ts.dimensions[0]

    def _conclude(self):
        centres = 0.5 * (self.edges[1:] + self.edges[:-1])
        depth = self.y_surface - centres
        order = np.argsort(depth)
        with np.errstate(invalid="ignore", divide="ignore"):
            vx = np.where(self._mass > 0, self._momentum / np.where(self._mass > 0, self._mass, 1), 0.0)
        solid = self._area / (self._width[:, None] * self.bin_height)
        self.results.y = depth[order]
        self.results.time = self._time
        self.results.vx = vx[:, order]
        self.results.solid_fraction = solid[:, order]
        self.results.count = self._count[:, order]
