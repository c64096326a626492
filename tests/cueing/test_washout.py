import math

import numpy as np
import pytest

from cueing.interface import CueReference, PlatformFeedback
from cueing.vestibular import GRAVITY, REST_STIMULUS
from cueing.washout import ClassicalWashout, RotationalChannel, TiltChannel, TranslationalChannel, WashoutConfig

PERIOD = 0.01
REST = PlatformFeedback(np.zeros(6), np.zeros(6))


def run(washout, stimulus):
    washout.reset(REST)
    out = [washout.make_step(CueReference(s, np.zeros(6)), REST) for s in stimulus]
    return np.array([c.pose for c in out]), np.array([c.pose_rate for c in out])


def test_sustained_acceleration_washes_out_translation_and_tilts_to_asin_a_over_g():
    washout = ClassicalWashout(WashoutConfig(), PERIOD)
    amplitude = 1.5
    stimulus = np.tile(REST_STIMULUS, (6000, 1))
    stimulus[100:, 0] += amplitude
    poses, rates = run(washout, stimulus)
    x, pitch = poses[:, 0], poses[:, 4]
    assert np.abs(x[150:300]).max() > 0.05  # the onset is given by translation ...
    assert abs(x[-1]) < 1e-3 and abs(rates[-1, 0]) < 1e-3  # ... and washed out back to neutral
    assert pitch[-1] == pytest.approx(-math.asin(amplitude / GRAVITY), rel=1e-3)  # nose-up, held
    tilt_rate = np.abs(np.diff(pitch)) / PERIOD
    assert tilt_rate.max() <= math.radians(WashoutConfig().tilt_pitch.rate_limit_deg_s) * (1 + 1e-9)


def test_lateral_step_rolls_left_side_up_and_angles_are_limited():
    washout = ClassicalWashout(WashoutConfig(tilt_roll=TiltChannel(angle_limit_deg=5.0)), PERIOD)
    stimulus = np.tile(REST_STIMULUS, (6000, 1))
    stimulus[100:, 1] += 3.0  # a left turn
    poses, _ = run(washout, stimulus)
    assert poses[-1, 3] == pytest.approx(math.radians(5.0))  # positive roll, clipped at the limit


def test_rotational_channel_is_high_passed():
    config = WashoutConfig()
    washout = ClassicalWashout(config, PERIOD)
    stimulus = np.tile(REST_STIMULUS, (8000, 1))
    stimulus[100:, 5] += 0.3  # a sustained yaw rate
    poses, rates = run(washout, stimulus)
    assert rates[100, 5] == pytest.approx(0.3 * config.yaw.gain, rel=0.02)  # the onset is reproduced ...
    assert abs(poses[-1, 5]) < 1e-3  # ... and the yaw returns to neutral


def test_channels_are_validated():
    with pytest.raises(ValueError):
        TranslationalChannel(natural_frequency_rad_s=0.0)
    with pytest.raises(ValueError):
        RotationalChannel(gain=-1.0)
