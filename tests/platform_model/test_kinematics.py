import mujoco
import numpy as np
import pytest

from platform_model.build import build_model
from platform_model.kinematics import RigKinematics
from platform_model.limits import TABLE_1
from platform_model.rig import ACTUATORS, DOF_JOINTS


@pytest.fixture(scope="module")
def model():
    return build_model()[0]


def random_poses(n, seed=7, fraction=0.6):
    rng = np.random.default_rng(seed)
    return rng.uniform(-fraction, fraction, size=(n, 6)) * TABLE_1.position


def test_inverse_kinematics_matches_mujoco_actuator_lengths(model):
    kin = RigKinematics.from_model(model)
    data = mujoco.MjData(model)
    actuators = [model.actuator(a).id for a in ACTUATORS]
    for pose in random_poses(20):
        for value, joint in zip(pose, DOF_JOINTS.values(), strict=True):
            data.joint(joint).qpos[0] = value
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(kin.actuator_positions(pose), data.actuator_length[actuators], atol=1e-12)


def test_jacobian_matches_finite_differences(model):
    kin = RigKinematics.from_model(model)
    eps = 1e-7
    for pose in random_poses(5, seed=3):
        numeric = np.column_stack(
            [
                (kin.actuator_positions(pose + eps * e) - kin.actuator_positions(pose - eps * e)) / (2 * eps)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(kin.jacobian(pose), numeric, atol=1e-7)


def test_structured_inverse_jacobian_is_the_inverse(model):
    kin = RigKinematics.from_model(model)
    for pose in random_poses(20, seed=5, fraction=1.0):
        jacobian = kin.jacobian(pose)
        np.testing.assert_allclose(kin.inverse_jacobian(jacobian), np.linalg.inv(jacobian), atol=1e-12)
    with pytest.raises(ValueError, match="singular"):
        kin.inverse_jacobian(np.zeros((6, 6)))


def test_stroke_matrix_is_the_small_angle_jack_geometry(model):
    kin = RigKinematics.from_model(model)
    top = kin.geometry.top_anchors
    # extension = z + a_y * roll - a_x * pitch for a vertical jack with top anchor a in the pivot plane
    expected = np.column_stack([np.ones(3), top[:, 1], -top[:, 0]])
    np.testing.assert_allclose(kin.stroke_matrix(), expected, atol=1e-12)


def test_neutral_pose_has_neutral_lengths(model):
    kin = RigKinematics.from_model(model)
    np.testing.assert_allclose(kin.jack_extensions(np.zeros(6)), 0.0, atol=1e-15)
    np.testing.assert_allclose(kin.neutral_lengths, 0.65)


def test_the_kept_pass_is_the_fresh_one(model):
    """The last evaluation with derivatives is reused only for the same (z, roll, pitch)."""
    kept, fresh = RigKinematics.from_model(model), RigKinematics.from_model(model)
    poses = random_poses(30, seed=3)
    for a, b in zip(poses[:-1], poses[1:], strict=True):
        kept.jack_states(float(a[2]), float(a[3]), float(a[4]))  # the envelope's pass
        for pose in (a, b):  # the same pose (kept), then another (not stale)
            for got, want in zip(kept.evaluate(pose), RigKinematics.from_model(model).evaluate(pose), strict=True):
                np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(kept.jack_extensions(a), fresh.jack_extensions(a))
