import math

import numpy as np
import pytest

from platform_model.limits import DOF_NAMES, TABLE_1, CoupledLimit, DofLimit


def test_table_1_is_read_as_total_travel_centred_on_neutral():
    assert TABLE_1.x.position == pytest.approx(0.5)
    assert TABLE_1.z.position == pytest.approx(0.15)
    assert TABLE_1.roll.position == pytest.approx(math.radians(15.0))
    assert TABLE_1.pitch.position == pytest.approx(math.radians(12.0))
    assert TABLE_1.yaw.position == pytest.approx(math.radians(25.0))


def test_table_1_rates_and_accelerations_in_si_and_radians():
    np.testing.assert_allclose(TABLE_1.velocity[:3], [1.3, 1.3, 0.9])
    np.testing.assert_allclose(TABLE_1.acceleration[:3], [3.3, 3.6, 4.9])
    np.testing.assert_allclose(np.degrees(TABLE_1.velocity[3:]), [112.0, 61.0, 61.0])
    np.testing.assert_allclose(np.degrees(TABLE_1.acceleration[3:]), [600.0, 600.0, 240.0])


def test_vectors_follow_dof_order():
    for i, name in enumerate(DOF_NAMES):
        assert TABLE_1.position[i] == TABLE_1.dof(name).position


def test_invalid_limits_are_rejected():
    with pytest.raises(ValueError):
        DofLimit(0.0, 1.0, 1.0)
    with pytest.raises(ValueError):
        DofLimit(1.0, float("nan"), 1.0)
    with pytest.raises(KeyError):
        TABLE_1.dof("surge")
    with pytest.raises(ValueError):
        TABLE_1.scaled(1.5)
    with pytest.raises(ValueError):
        CoupledLimit(names=("a",), matrix=((1.0, 0.0),), bound=(1.0,))


def test_scaled_limits():
    half = TABLE_1.scaled(0.5)
    np.testing.assert_allclose(half.position, 0.5 * TABLE_1.position)
    np.testing.assert_allclose(half.acceleration, 0.5 * TABLE_1.acceleration)
