"""MPC motion cueing with a vestibular model (the paper's algorithm), one QP per period.

Per control period (:meth:`MpcCueing.make_step`):

1. **State.** The controller's model state is the *commanded* motion (canal and otolith
   states, positions, velocities, angles), driven by the inputs it applied. The platform
   follows its setpoints with an effective delay (``platform_delay_s``); the measured
   platform state is compared with the command that long ago, and the difference moves
   the model state (all of it, history included) with a first-order gain of time constant
   ``feedback_time_constant_s``. So a clamped setpoint, a saturated servo or a drift is
   corrected, while the servo's ordinary lag is not fed back. Feeding the measured state in
   directly makes the setpoint chase a measurement that lags it: on the default lap with the
   20 ms servo delay the rig then oscillated at 26 Hz (specific-force ripple of 30 m/s^2
   RMS), or the cues came out inverted. Wang's augmented state ``[dx(k); y(k)]`` takes the
   increment ``dx(k) = x(k) - A^-1 (x(k) - B u(k-1))``: the step from the state that the model,
   driven by the last input, says led to the current one, so the predictions are exactly
   ``x(k+1) = A x(k) + B u(k)``.
2. **Reference.** The perceived target, held constant over the horizon (the paper), or in
   ``preview`` mode the known future perceived target, read ``platform_delay_s`` ahead
   (what is commanded now is felt that much later). Positions, angles and translational
   velocities have the reference zero: the washout is done by the optimiser.
3. **QP.** Only vectors change: ``f``, and the row bounds. Tilt coordination is not
   programmed anywhere: gravity in the model makes tilting the cheapest way to render a
   sustained specific force.
4. **Command.** The model's state after the first move: pose and pose rate at the end of
   the period. Consecutive commands are the integral of the applied inputs, so a change of
   plan never makes the setpoint jump (taking a pose further along the plan, to "lead" the
   delay, did: a 3 kN surge force spike each time the plan changed).

A failed, non-finite or late solve never reaches the output: the controller follows the
shifted previous plan (status ``FALLBACK``), and when that plan is used up it holds the
last pose (status ``HOLD``). It recovers as soon as a solve succeeds again.
"""

from __future__ import annotations

import math

import numpy as np

from cueing.interface import CueCommand, CueReference, PlatformFeedback, StepStatus
from cueing.mpc.config import MpcConfig
from cueing.mpc.prediction import build_prediction, constrained_steps, move_steps
from cueing.mpc.qp import CondensedQP, QPBounds
from cueing.mpc.solvers import PiqpDense, QPSolution, QPSolver, QPStatus
from cueing.perception_model import ANGLES, POSITIONS, VELOCITIES, build_perception_model
from platform_model.limits import ReferenceWorkspace


def qp_bounds(config: MpcConfig, workspace: ReferenceWorkspace) -> QPBounds:
    """The limits the MPC enforces: the workspace times the margin, and the tilt-rate limit.

    Parameters
    ----------
    config : MpcConfig
        Margin, tilt-rate limit, control period.
    workspace : ReferenceWorkspace
        The platform workspace in reference-point coordinates.

    Returns
    -------
    QPBounds
        Bounds in SI units and radians.
    """
    margin = config.limit_margin
    rate = margin * np.asarray(workspace.angular_velocity)
    if config.tilt_rate_limit_deg_s is not None:  # kept below the threshold by the margin too
        rate[:2] = np.minimum(rate[:2], margin * math.radians(config.tilt_rate_limit_deg_s))
    alpha = margin * np.asarray(workspace.angular_acceleration)
    return QPBounds(
        pose_rows=workspace.pose.matrix_array,
        pose_limit=margin * workspace.pose.bound_array,
        velocity_limit=margin * np.asarray(workspace.velocity),
        acceleration_rows=workspace.acceleration.matrix_array,
        acceleration_limit=margin * workspace.acceleration.bound_array,
        rate_limit=rate,
        move_limit=np.concatenate([np.full(3, np.inf), alpha * config.control_period_s]),
    )


class MpcCueing:
    """The MPC motion cueing algorithm (implements :class:`cueing.interface.CueingAlgorithm`).

    Parameters
    ----------
    config : MpcConfig
        Horizons, weights, limits, preview, delay.
    workspace : ReferenceWorkspace
        The platform workspace in the coordinates of the motion reference point the
        controller plans for (its poses in and out are that point's).
    solver : QPSolver, optional
        QP backend; PIQP dense by default.
    """

    def __init__(self, config: MpcConfig, workspace: ReferenceWorkspace, solver: QPSolver | None = None) -> None:
        self.config = config
        self.model = build_perception_model(config.vestibular, config.control_period_s)
        moves = move_steps(config.prediction_horizon, config.control_moves, config.move_spacing)
        self.prediction = build_prediction(self.model, config.prediction_horizon, moves)
        self.bounds = qp_bounds(config, workspace)
        self.qp = CondensedQP(
            self.prediction,
            config.weights,
            self.bounds,
            constrained_steps(config.prediction_horizon, config.constrained_steps),
            config.slack_weight,
            config.control_period_s,
        )
        self.solver = solver if solver is not None else PiqpDense()
        self.solver.setup(self.qp.hessian, self.qp.rows)
        self._kin = self.model.kinematic_index
        a_inv = np.linalg.inv(self.model.a)
        self._back_state = np.eye(self.model.n_states) - a_inv  # dx = (I - A^-1) x + A^-1 B u_prev
        self._back_input = a_inv @ self.model.b
        tau = config.feedback_time_constant_s
        self._feedback_gain = 1.0 if tau == 0 else 1.0 - math.exp(-config.control_period_s / tau)
        self._delay = config.delay_steps
        self.last_solution: QPSolution | None = None
        self.reset(PlatformFeedback(np.zeros(6), np.zeros(6)))

    @property
    def control_period_s(self) -> float:
        """Control period [s]."""
        return self.config.control_period_s

    @property
    def preview_steps(self) -> int:
        """Future reference steps used (horizon plus delay in preview mode, else 0)."""
        return self.config.prediction_horizon + self._delay if self.config.preview else 0

    @property
    def last_input(self) -> np.ndarray:
        """Model input applied in the last step: accelerations [m/s^2], Euler rates [rad/s], (6,)."""
        return self._u_prev.copy()

    def reset(self, feedback: PlatformFeedback) -> None:
        """Start from the measured state with the perception at rest."""
        self._x = np.zeros(self.model.n_states)
        self._x[self._kin] = self._kinematic_state(feedback)
        self._commanded = np.tile(self._x[self._kin], (self._delay + 1, 1))  # ring: k-L .. k
        self._oldest = 0
        self._u_prev = np.zeros(6)
        self._plan: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # x_aug, u_prev, z
        self._plan_age = 0
        self._last_pose = feedback.pose.copy()
        self.last_solution = None

    @staticmethod
    def _kinematic_state(feedback: PlatformFeedback) -> np.ndarray:
        """Measured (p, v, angles) in the model's kinematic state order."""
        return np.concatenate([feedback.pose[:3], feedback.velocity[:3], feedback.pose[3:]])

    def _reference(self, reference: CueReference) -> np.ndarray:
        if not self.config.preview or reference.preview_perceived is None:
            return np.asarray(reference.perceived, dtype=float)
        preview = np.asarray(reference.preview_perceived, dtype=float)[self._delay :]
        horizon = self.config.prediction_horizon
        if preview.shape[0] >= horizon:
            return preview[:horizon]
        if preview.shape[0] == 0:
            return np.tile(reference.perceived, (horizon, 1))
        pad = np.repeat(preview[-1:], horizon - preview.shape[0], axis=0)  # hold the last known value
        return np.vstack([preview, pad])

    def observe(self, feedback: PlatformFeedback) -> np.ndarray:
        """The model state corrected by this measurement (see the module docstring)."""
        x = self._x.copy()
        error = self._kinematic_state(feedback) - self._commanded[self._oldest]
        correction = self._feedback_gain * error
        x[self._kin] += correction
        self._commanded += correction  # the history moves with the model
        return x

    def augmented_state(self, x: np.ndarray) -> np.ndarray:
        """Wang's augmented state ``[dx(k); y(k)]`` for the model state ``x``."""
        dx = self._back_state @ x + self._back_input @ self._u_prev
        return np.concatenate([dx, self.model.c @ x + self.model.d @ self._u_prev])

    def make_step(self, reference: CueReference, feedback: PlatformFeedback) -> CueCommand:
        """One control period: solve the QP and return the pose setpoint.

        Parameters
        ----------
        reference : CueReference
            Perceived target (and its preview).
        feedback : PlatformFeedback
            Measured platform pose and velocity.

        Returns
        -------
        CueCommand
            Pose and pose rate for the end of the period, the status, solver time and
            iterations.
        """
        x = self.observe(feedback)
        x_aug = self.augmented_state(x)
        ref = self._reference(reference)
        f = self.qp.linear_term(x_aug, self._u_prev, ref)
        lower, upper = self.qp.row_bounds(x_aug, self._u_prev)
        solution = self.solver.solve(f, lower, upper, self.qp.x_lower, self.qp.x_upper)
        self.last_solution = solution
        budget = self.config.time_budget_s
        ok = (
            solution.status == QPStatus.SOLVED
            and bool(np.all(np.isfinite(solution.x)))
            and (budget is None or solution.solve_time_s <= budget)
        )
        if ok:
            self._plan = (x_aug, self._u_prev.copy(), solution.x.copy())
            self._plan_age = 0
            status = StepStatus.OK
        else:
            self._plan_age += 1
            status = StepStatus.FALLBACK
        pose, rate, u_now = self._from_plan(self._plan_age)
        if pose is None:
            status = StepStatus.HOLD
            pose, rate, u_now = self._last_pose.copy(), np.zeros(6), np.zeros(6)
        self._last_pose = pose
        self._x = self.model.a @ x + self.model.b @ u_now  # the model, driven by what was applied
        if status == StepStatus.HOLD:  # the command stands still: so does the model
            self._x[self._kin] = self._kinematic_state(PlatformFeedback(pose, rate))
        self._commanded[self._oldest] = self._x[self._kin]
        self._oldest = (self._oldest + 1) % len(self._commanded)
        self._u_prev = u_now
        return CueCommand(pose, rate, status, solution.solve_time_s, solution.iterations)

    def _from_plan(self, age: int) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
        """Pose, pose rate and current input from the last good plan, ``age`` steps later."""
        if self._plan is None:
            return None, np.zeros(6), np.zeros(6)
        j = 1 + age
        if j > self.prediction.horizon:
            return None, np.zeros(6), np.zeros(6)
        x_aug, u_prev, z = self._plan
        moves = z[: self.qp.n_moves]
        y = self.prediction.free[j - 1] @ x_aug + self.prediction.forced[j - 1] @ moves
        u_cmd = u_prev + self.prediction.inputs[j - 1] @ moves  # input during the period ending at j
        u_now = u_prev + self.prediction.inputs[age] @ moves
        pose = np.concatenate([y[POSITIONS], y[ANGLES]])
        rate = np.concatenate([y[VELOCITIES], u_cmd[3:]])
        return pose, rate, u_now
