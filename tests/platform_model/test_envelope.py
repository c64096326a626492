import numpy as np
import pytest

from platform_model.build import build_model
from platform_model.checks import ConfigError
from platform_model.envelope import EnvelopeConfig, SafetyEnvelope
from platform_model.kinematics import RigKinematics
from platform_model.limits import TABLE_1
from platform_model.workspace import WorkspaceClamp

T = 0.01


@pytest.fixture(scope="module")
def clamp():
    model, design = build_model()
    return WorkspaceClamp(TABLE_1, RigKinematics.from_model(model), design.half_stroke_m)


def make(clamp, **kwargs):
    return SafetyEnvelope(EnvelopeConfig(**kwargs), TABLE_1, clamp, T)


def run(env, requests, rates=None):
    """Feed requests (N, 6); the outputs as (N + 1, 6) poses and rates, from rest."""
    poses, out_rates = [np.zeros(6)], [np.zeros(6)]
    for k, request in enumerate(requests):
        out = env.filter(request, np.zeros(6) if rates is None else rates[k])
        poses.append(out.pose)
        out_rates.append(out.pose_rate)
    return np.array(poses), np.array(out_rates)


def curve(poses, rates, samples=10):
    """The cubic Hermite curve the plant follows through the outputs: pose, velocity and
    acceleration at ``samples`` points per period (both ends included)."""
    s = np.linspace(0.0, 1.0, samples)[None, :, None]  # (period, sample, DOF)
    p0, p1, m0, m1 = poses[:-1, None], poses[1:, None], rates[:-1, None] * T, rates[1:, None] * T
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    a00, a10, a01, a11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
    position = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
    velocity = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / T
    acceleration = (a00 * p0 + a10 * m0 + a01 * p1 + a11 * m1) / T**2
    return position.reshape(-1, 6), velocity.reshape(-1, 6), acceleration.reshape(-1, 6)


def feasible(poses, rates, config=EnvelopeConfig(), acceleration_fraction=None):
    """Assert the plant's setpoint curve stays inside the envelope's limits."""
    position, velocity, acceleration = curve(poses, rates)
    fraction = config.acceleration_fraction if acceleration_fraction is None else acceleration_fraction
    assert np.all(np.abs(position) <= config.position_fraction * TABLE_1.position + 1e-9)
    assert np.all(np.abs(velocity) <= config.velocity_fraction * TABLE_1.velocity + 1e-9)
    assert np.all(np.abs(acceleration) <= fraction * TABLE_1.acceleration * (1 + 1e-9))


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
        np.testing.assert_array_equal(out.pose_rate, rate)


def test_a_step_request_is_approached_within_limits_without_overshoot(clamp):
    env = make(clamp)
    goal = np.array([0.4, -0.4, 0.05, 0.1, -0.08, 0.3])
    assert clamp.within_strokes(goal)
    poses, rates = run(env, np.tile(goal, (400, 1)))
    feasible(poses, rates)
    np.testing.assert_allclose(poses[-1], goal, atol=1e-9)  # it gets there
    assert np.all(np.abs(curve(poses, rates)[0]) <= np.abs(goal) + 1e-12)  # and does not overshoot


def test_it_brakes_before_the_end_of_the_range(clamp):
    env = make(clamp)
    poses, rates = run(env, np.tile([5.0, 0, 0, 0, 0, 0], (300, 1)))
    feasible(poses, rates)
    assert poses[-1, 0] == pytest.approx(EnvelopeConfig().position_fraction * TABLE_1.x.position, abs=1e-3)
    assert np.all(np.diff(curve(poses, rates)[0][:, 0]) >= -1e-12)  # no overshoot and bounce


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
    assert np.all(np.abs(v[50:]) <= config.return_fraction * TABLE_1.velocity + 1e-9)  # once slowed down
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
    poses, rates = run(env, np.tile(goal, (400, 1)))
    assert all(clamp.within_strokes(p) for p in poses)
    feasible(poses, rates, acceleration_fraction=1.05 * EnvelopeConfig().acceleration_fraction)


def test_config_is_checked():
    with pytest.raises(ConfigError):
        EnvelopeConfig(velocity_fraction=1.5)
    with pytest.raises(ConfigError):
        EnvelopeConfig(hold_fault_s=0.0)
