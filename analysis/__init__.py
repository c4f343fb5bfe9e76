"""longrunout analysis: one case from config to figure, one folder per step.

- ``scenes``: the config turned into one :class:`~analysis.scenes.Case` per LAMMPS run.
- ``dem/``: packing, contact law, deck values, running LAMMPS safely, cost model, stability map.
- ``post/``: LAMMPS output -> self-describing HDF5 (in-situ series, MDAnalysis dump readers).
- ``science/``: mu(I) calibration, comparisons with :mod:`theory`, figures, field data.

Imports run one way: theory <- scenes <- dem <- post <- science (``tests/test_layout.py``).
"""
