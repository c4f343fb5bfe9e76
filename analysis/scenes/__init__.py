"""Scenes and cases: the configuration turned into one row per LAMMPS run.

A *scene* is a named group of cases in the config (``acceleration``,
``deceleration``, ``runout``, ``steady``, ...).  Its lists (``h_d``, ``theta``,
``H_com``, ``width_d``, ``d``, ``g``, ``seed``) are crossed into *cases*.  A case
folder is named by the thickness and by every other parameter the scene sweeps
(a list of more than one value), e.g. ``h48``, ``h48_theta22_H2`` or ``h24_d0.05``:
one case can be asked for by path, ``results/<scene>/<case>/com.h5``.  A scene's
``d`` [m] and ``g`` [m/s^2] (default: ``material.d``, ``material.g``) replace
the material's values in ``case.material``, so every consumer sees the case's own.

A case runs at the scene's ``fidelity``, or at ``fidelity_by_h[h_d]`` when the
scene names one for its thickness (``fidelity_by_h: {24: fine}``: the 24 d cases
at fidelity ``fine``, the others at ``fidelity``); names and folders are the same.
The settled packing depends only on (fidelity, h, width, d, g, seed): it is made
once under ``results/packings/<fidelity>/h<h>_w<w>_s<seed>/`` (``_d<d>``,
``_g<g>`` appended when they differ from the material's) and shared by every
angle and drop height.

A config is read by :func:`load_config` or checked in place by
:func:`check_config`: numbers written ``1.31e10`` (a string to PyYAML) are
read as numbers, thicknesses keying ``fidelity_by_h`` become canonical strings
(``24:`` and ``"24.0":`` -> ``"24"``), then the JSON schema (defaults filled in) and the rules it
cannot express are checked; every error names its key (``scenes.steady.theta[1]``).
"""

from analysis.scenes.errors import *  # noqa: F401,F403
from analysis.scenes.schema import *  # noqa: F401,F403
from analysis.scenes.incline import *  # noqa: F401,F403
from analysis.scenes.incline import _fmt  # noqa: F401  (path-safe numbers, used by the other kinds' names)
from analysis.scenes.collapse import *  # noqa: F401,F403
from analysis.scenes.shear import *  # noqa: F401,F403
from analysis.scenes.threshold import *  # noqa: F401,F403
from analysis.scenes.slide import *  # noqa: F401,F403
from analysis.scenes.config import *  # noqa: F401,F403
