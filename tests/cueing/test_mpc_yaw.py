"""The perception model linearised about a yaw, and the MPC following the yaw (MpcConfig.yaw_bin_deg)."""

import math

import numpy as np
import pytest

from cueing.interface import CueReference, PlatformFeedback, StepStatus
from cueing.mpc.config import MpcConfig
from cueing.mpc.controller import MpcCueing
from cueing.mpc.solvers import DaqpActiveSet
from cueing.perception_model import PERCEIVED, build_perception_model
from cueing.vestibular import REST_STIMULUS, OtolithParameters
from platform_model.limits import TABLE_1, ReferenceWorkspace


@pytest.mark.parametrize("yaw_deg", [0.0, 25.0, -90.0])
def test_a_held_ground_frame_carriage_acceleration_is_felt_rotated_into_the_yawed_cockpit(yaw_deg):
    psi = math.radians(yaw_deg)
    model = build_perception_model(yaw_rad=psi)
    u = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])  # the lateral carriage accelerates to the ground's +y
    # the perceived specific force settles at the otolith gain times R(psi)^T a (positions grow, f does not):
    # the steady state of the perception states, the angles staying zero
    perception = model.perception_index
    a_p, b_p = model.a[np.ix_(perception, perception)], model.b[perception]
    x_p = np.linalg.solve(np.eye(len(perception)) - a_p, b_p @ u)
    y = model.c[:, perception] @ x_p + model.d @ u
    gain = OtolithParameters().gain
    np.testing.assert_allclose(y[PERCEIVED][:2], gain * np.array([math.sin(psi), math.cos(psi)]), atol=1e-9)


def test_the_mpc_relinearises_about_the_yaw_it_is_at():
    workspace = ReferenceWorkspace.linearised(TABLE_1)
    mpc = MpcCueing(MpcConfig(yaw_bin_deg=5.0), workspace, DaqpActiveSet())
    yawed = PlatformFeedback(np.array([0, 0, 0, 0, 0, math.radians(11.0)]), np.zeros(6))
    mpc.reset(yawed)
    command = mpc.make_step(CueReference(REST_STIMULUS, np.zeros(6)), yawed)
    assert command.status == StepStatus.OK
    assert mpc.linearisation_yaw == pytest.approx(math.radians(10.0))  # the 10 deg bin's model
    level = PlatformFeedback(np.zeros(6), np.zeros(6))
    mpc.reset(level)
    assert mpc.make_step(CueReference(REST_STIMULUS, np.zeros(6)), level).status == StepStatus.OK
    assert mpc.linearisation_yaw == 0.0  # back to the level model
    plain = MpcCueing(MpcConfig(), workspace, DaqpActiveSet())
    plain.reset(yawed)
    plain.make_step(CueReference(REST_STIMULUS, np.zeros(6)), yawed)
    assert plain.linearisation_yaw == 0.0  # the paper's model ignores the yaw
