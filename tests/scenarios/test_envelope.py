import numpy as np
import pytest

from platform_model.build import build_model
from platform_model.kinematics import RigKinematics
from platform_model.limits import TABLE_1
from platform_model.workspace import WorkspaceClamp
from scenarios.envelope import EnvelopeConfig, SafetyEnvelope
from scenarios.errors import InputError

T = 0.01


@pytest.fixture(scope="module")
def clamp():
    model, design = build_model()
    return WorkspaceClamp(TABLE_1, RigKinematics.from_model(model), design.half_stroke_m)


def make(clamp, **kwargs):
    return SafetyEnvelope(EnvelopeConfig(**kwargs), TABLE_1, clamp, T)


def feasible(poses, config=EnvelopeConfig()):
    v = np.diff(poses, axis=0) / T
    a = np.diff(v, axis=0) / T
    assert np.all(np.abs(poses) <= config.position_fraction * TABLE_1.position + 1e-12)
    assert np.all(np.abs(v) <= config.velocity_fraction * TABLE_1.velocity + 1e-9)
    assert np.all(np.abs(a) <= config.acceleration_fraction * TABLE_1.acceleration + 1e-6)


def test_a_request_inside_the_envelope_passes_unchanged(clamp):
    env = make(clamp)
    scale = np.array([1, 1, 0.3, 0.5, 0.5, 0.5])
    for k in range(1, 500):
        t = k * T
        pose = 0.1 * (1 - np.cos(0.5 * t)) * scale  # starts at rest: no infinite acceleration
        rate = 0.05 * np.sin(0.5 * t) * scale
        out = env.filter(pose, rate)
        assert not out.intervened.any()
        np.testing.assert_array_equal(out.pose, pose)
        np.testing.assert_array_equal(out.rate, rate)


def test_a_step_request_is_approached_within_limits_without_overshoot(clamp):
    env = make(clamp)
    goal = np.array([0.4, -0.4, 0.05, 0.1, -0.08, 0.3])
    assert clamp.within_strokes(goal)
    poses = np.array([env.filter(goal, np.zeros(6)).pose for _ in range(400)])
    feasible(np.vstack([np.zeros(6), poses]))
    np.testing.assert_allclose(poses[-1], goal, atol=1e-9)  # it gets there
    assert np.all(np.abs(poses) <= np.abs(goal) + 1e-12)  # and does not overshoot


def test_it_brakes_before_the_end_of_the_range(clamp):
    env = make(clamp)
    poses = np.array([env.filter(np.array([5.0, 0, 0, 0, 0, 0]), np.zeros(6)).pose for _ in range(300)])
    feasible(np.vstack([np.zeros(6), poses]))
    assert poses[-1, 0] == pytest.approx(TABLE_1.x.position)
    assert np.all(np.diff(poses[:, 0]) >= -1e-12)  # no overshoot and bounce


def test_nan_request_trips_a_smooth_return_to_neutral(clamp):
    env = make(clamp)
    pose = np.array([0.3, -0.2, 0.05, 0.1, -0.1, 0.2])
    for _ in range(300):
        env.filter(pose, np.zeros(6))
    out = env.filter(np.full(6, np.nan), np.zeros(6))
    assert out.fault is not None and "non-finite" in out.fault
    poses = [out.pose]
    for _ in range(1500):
        out = env.filter(pose, np.zeros(6))  # even a valid request is ignored once tripped
        poses.append(out.pose)
    poses = np.array(poses)
    config = EnvelopeConfig()
    v = np.diff(poses, axis=0) / T
    assert np.all(np.abs(v) <= config.return_fraction * TABLE_1.velocity + 1e-9)
    np.testing.assert_allclose(poses[-1], 0.0, atol=1e-9)
    assert np.all(np.isfinite(poses))


def test_holding_too_long_is_a_fault(clamp):
    env = make(clamp, hold_fault_s=0.2)
    for _ in range(19):
        assert env.filter(np.zeros(6), np.zeros(6), holding=True).fault is None
    assert "held" in env.filter(np.zeros(6), np.zeros(6), holding=True).fault


def test_strokes_are_respected(clamp):
    env = make(clamp)
    target = np.array([0, 0, TABLE_1.z.position, TABLE_1.roll.position, -TABLE_1.pitch.position, 0])
    out = None
    for _ in range(500):
        out = env.filter(target, np.zeros(6))
    assert out.stroke_limited
    assert clamp.within_strokes(out.pose)


def test_an_unreachable_combination_is_braked_at_the_strokes(clamp):
    env = make(clamp)
    goal = np.array([0.4, -0.4, 0.1, 0.2, -0.15, 0.3])  # the front jack would need 0.205 m
    poses = np.array([env.filter(goal, np.zeros(6)).pose for _ in range(400)])
    assert all(clamp.within_strokes(p) for p in poses)
    a = np.diff(np.vstack([np.zeros((2, 6)), poses]), 2, axis=0) / T**2
    assert np.all(np.abs(a) <= 1.05 * EnvelopeConfig().acceleration_fraction * TABLE_1.acceleration)


def test_config_is_checked():
    with pytest.raises(InputError):
        EnvelopeConfig(velocity_fraction=1.5)
    with pytest.raises(InputError):
        EnvelopeConfig(hold_fault_s=0.0)
