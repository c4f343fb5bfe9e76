"""Calibration of the theory from steady DEM flows on the slope: mu(I) (Eqs. 3-5), the flowing
solid fraction, and a Navier basal slip law.  The method, step by step: docs/calibration.md.

One module per step, in the order a case goes through them:

- ``measure``: one steady flow (its window, stresses, shear rate, I, bulk and base) -> ``SteadyCase``;
- ``mu_fit``: the linear law (Eq. 5) and the saturating law, with covariances;
- ``slip_fit``: the two Navier slip laws and the test of one law for every flow;
- ``calibrate``: the fits combined into ``Calibration`` (written as rheology.json), ``load_rheology``;
- ``check``: the calibration check, steady v_COM of every flow against every model;
- ``sources``: the calibration the theory uses (config key ``calibration``: plane shear or incline,
  linear or saturating form), written as the theory's rheology.json;
- ``basal_slip``: the base's own kinematics (first layer against basal stress and shear rate), two slip laws;
- ``compare_sources``: plane shear against the incline calibration on the tracked tables (a command).

Everything is re-exported here, so ``from analysis.science import calibration as cal`` reaches it all.
"""
from analysis.science.calibration.measure import *  # noqa: F401,F403
from analysis.science.calibration.measure import (AIM_REL, AVERAGE_KEYS, MIN_SNAPSHOTS, N_BASE_D,  # noqa: F401
                                                  N_TOP_D, SLIP_FIRST, SLIP_VELOCITY, WINDOW_BINS,
                                                  WINDOW_START_TOL)
from analysis.science.calibration.mu_fit import *  # noqa: F401,F403
from analysis.science.calibration.slip_fit import *  # noqa: F401,F403
from analysis.science.calibration.calibrate import *  # noqa: F401,F403
from analysis.science.calibration.check import *  # noqa: F401,F403
from analysis.science.calibration.calibrate import _clean  # noqa: F401  (JSON-safe copies, used by figures)
