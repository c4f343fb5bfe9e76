"""Initial packing: the paper's diameters, no overlaps, a closed base."""
import numpy as np
import pytest

from analysis.dem import packing


@pytest.mark.parametrize("h_d, width_d, seed", [(12, 16, 1), (24, 48, 7), (48, 20, 3)])
def test_loose_packing_has_no_overlap_and_closed_base(h_d, width_d, seed):
    p = packing.loose_packing(h_d, width_d, 0.1, seed)
    assert packing.min_gap(p) > -1e-12
    base = p.atom_type == packing.TYPE_BASE
    # touching base disks fill the periodic width exactly: no gap to fall through
    assert p.diameter[base].sum() == pytest.approx(p.width, rel=1e-12)
    flow = ~base
    assert np.all(p.y[flow] - p.diameter[flow] / 2 > p.diameter[base].max() / 2)


def test_diameters_follow_the_truncated_gaussian():
    d = packing.truncated_gaussian_diameters(20000, 0.1, np.random.default_rng(0))
    assert d.min() >= 0.08 and d.max() <= 0.12
    # a Gaussian with std = mean is nearly flat over +-0.2 mean: mean ~ d, var ~ (0.4 d)^2 / 12
    assert d.mean() == pytest.approx(0.1, rel=0.01)
    assert d.std() == pytest.approx(0.04 / np.sqrt(12), rel=0.05)


def test_same_seed_same_packing():
    a, b = packing.loose_packing(12, 16, 0.1, 5), packing.loose_packing(12, 16, 0.1, 5)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.diameter, b.diameter)


def test_bad_input():
    with pytest.raises(ValueError, match="h_d must be > 0"):
        packing.loose_packing(0, 16, 0.1, 1)
    with pytest.raises(ValueError, match="width_d must be >= 4"):
        packing.loose_packing(12, 2, 0.1, 1)
