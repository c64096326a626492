import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from platform_model.limits import TABLE_1
from platform_model.reference_point import ReferencePoint

EYE = ReferencePoint(np.array([0.05, -0.1, 0.8]))  # off every axis, so that every term of the lever counts


def _rotation(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written as the product (independent of the module's expansion)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


vectors = st.tuples(*[st.floats(-1.5, 1.5)] * 6).map(lambda v: np.array(v) * TABLE_1.position)


@settings(max_examples=100)
@given(pose=vectors, rate=vectors)
def test_from_dof_inverts_to_dof_and_the_angles_are_shared(pose, rate):
    dof_pose, dof_rate = EYE.to_dof(pose, rate)
    np.testing.assert_array_equal(dof_pose[3:], pose[3:])
    np.testing.assert_array_equal(dof_rate[3:], rate[3:])
    back_pose, back_rate = EYE.from_dof(dof_pose, dof_rate)
    np.testing.assert_allclose(back_pose, pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back_rate, rate, rtol=0, atol=1e-12)


@settings(max_examples=100)
@given(pose=vectors)
def test_the_dof_pose_is_the_pivot_under_the_reference_point(pose):
    dof_pose, _ = EYE.to_dof(pose, np.zeros(6))
    lever = _rotation(*pose[3:]) @ EYE.offset
    np.testing.assert_allclose(dof_pose[:3], pose[:3] - (lever - EYE.offset), rtol=0, atol=1e-12)


def test_the_rates_are_the_time_derivatives_of_the_poses():
    """Along a smooth trajectory with all three angles moving: central differences of the
    transformed poses against the transformed rates (this checks the angular velocity)."""
    rng = np.random.default_rng(3)
    amplitude = rng.uniform(0.3, 1.0, 6) * TABLE_1.position
    frequency, phase = rng.uniform(0.2, 2.0, 6), rng.uniform(0.0, 6.0, 6)

    def reference(t):
        w = 2 * np.pi * frequency
        return amplitude * np.sin(w * t + phase), amplitude * w * np.cos(w * t + phase)

    h = 1e-6
    for t in rng.uniform(0.0, 10.0, 20):
        for transform in (EYE.to_dof, EYE.from_dof):
            ahead, behind = transform(*reference(t + h)), transform(*reference(t - h))
            _, rate = transform(*reference(t))
            np.testing.assert_allclose((ahead[0] - behind[0]) / (2 * h), rate, rtol=0, atol=1e-7)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("axis", [3, 4, 5])
def test_a_non_finite_orientation_gives_nan(bad, axis):
    pose = np.full(6, 0.1)
    pose[axis] = bad
    for transform in (EYE.to_dof, EYE.from_dof):
        out_pose, out_rate = transform(pose, np.zeros(6))
        assert np.isnan(out_pose).all() and np.isnan(out_rate).all()


def test_the_pivot_itself_is_the_identity():
    pivot = ReferencePoint(np.zeros(3))
    pose, rate = np.array([0.1, -0.2, 0.05, 0.1, -0.1, 0.3]), np.array([0.3, 0.2, -0.1, 0.5, -0.4, 0.2])
    for transform in (pivot.to_dof, pivot.from_dof):
        out_pose, out_rate = transform(pose, rate)
        np.testing.assert_array_equal(out_pose, pose)
        np.testing.assert_array_equal(out_rate, rate)
