"""seat_sim.simulation helpers of the simulator node (no ROS)."""

import numpy as np
import pytest

from seat_sim.simulation import RollingRms

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("batch", [1, 7, 300, 499, 500, 1000, 1234])
def test_rolling_rms_is_over_exactly_the_last_window_samples(batch):
    # what the simulator's diagnostics call "the r.m.s. of the last second", for any batch
    # size (a loaded machine publishes larger batches)
    rng = np.random.default_rng(batch)
    window, n = 500, 3700
    floor, cushion = rng.standard_normal(n), 2.0 * rng.standard_normal(n)
    rms = RollingRms(window)
    assert all(np.isnan(rms.rms()))
    for k0 in range(0, n, batch):
        rms.update(floor[k0 : k0 + batch], cushion[k0 : k0 + batch])
        k1 = min(n, k0 + batch)
        last = slice(max(0, k1 - window), k1)  # fewer before the window has filled
        expected = [np.sqrt(np.mean(x[last] ** 2)) for x in (floor, cushion)]
        np.testing.assert_allclose(rms.rms(), expected, rtol=1e-12)
    rms.clear()
    assert all(np.isnan(rms.rms()))
