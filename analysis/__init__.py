"""longrunout analysis: files and arrays.

Readers of LAMMPS output (in-situ fix output and per-atom dumps via MDAnalysis),
self-describing HDF5 writers, calibration of the mu(I) rheology and the
comparison of DEM results with :mod:`theory`.  May import :mod:`theory`;
:mod:`theory` never imports this package.
"""
