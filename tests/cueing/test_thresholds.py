import math

import pytest

from cueing.thresholds import DEFAULT_THRESHOLDS, PerceptionThresholds


def test_default_thresholds_in_channel_order():
    values = DEFAULT_THRESHOLDS.channels
    assert values.shape == (6,)
    assert values[0] == pytest.approx(0.17) and values[2] == pytest.approx(0.28)
    assert values[5] == pytest.approx(math.radians(2.6))
    assert DEFAULT_THRESHOLDS.tilt_rate_deg_s == pytest.approx(3.0)


@pytest.mark.parametrize("kwargs", [{"specific_force": (0.1, 0.1)}, {"angular_velocity": (0.1, -0.1, 0.1)},
                                    {"tilt_rate": 0.0}, {"tilt_rate": math.inf}])
def test_bad_thresholds_rejected(kwargs):
    with pytest.raises(ValueError):
        PerceptionThresholds(**kwargs)
