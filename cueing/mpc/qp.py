"""The condensed QP of the MPC: constant matrices built once, vectors updated per step.

Decision vector ``z = [dU; s]``: the ``Nc * nu`` input moves, then one slack ``s`` shared
by all state rows. Cost (1) of the paper, with the tracking and input terms averaged over
the horizon::

    J = 1/Np sum_j |y(k+j) - r(k+j)|^2_Q + 1/Np sum_j |u(k+j)|^2_Lambda
        + sum_i |du_i|^2_Gamma + rho |s|^2
      = 1/2 z' H z + f' z + const

Constraints (``lower <= A z <= upper`` and simple bounds on ``z``), all in the
coordinates of the motion reference point (see :class:`platform_model.limits.ReferenceWorkspace`):

- quantities ``q`` at the constrained steps ``j``: the pose rows (DOF positions, jack
  strokes) and the translational velocities, each divided by its limit so that all read
  as fractions of their limit: ``-1 <= T y(k+j) / q_max - s <= 1``. The slack shifts the
  window of every row by the same fraction; its penalty is large, so it is (close to) zero
  whenever the constraints can be met, and the QP is always feasible. One shared slack
  rather than one per quantity keeps the QP small (the dense interior-point backend's cost
  grows with the square of the variables), and the scaling helps its conditioning;
- at every move (exact: inputs are held between moves) the acceleration rows (the DOF
  accelerations, from the translational inputs and the angular acceleration ``du/Ts``) and
  the roll, pitch, yaw rates;
- simple bounds on the rotational moves: ``|du| <= alpha_max * Ts``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cueing.mpc.config import MpcWeights
from cueing.mpc.prediction import Prediction
from cueing.perception_model import ANGLES, PERCEIVED, POSITIONS, VELOCITIES


@dataclass(frozen=True)
class QPBounds:
    """Limits the QP enforces, in SI units and radians.

    Parameters
    ----------
    pose_rows : numpy.ndarray
        Rows over the reference-point pose, (m_p, 6).
    pose_limit : numpy.ndarray
        Symmetric bound of each pose row, (m_p,) [m or rad].
    velocity_limit : numpy.ndarray
        Bound of the translational velocities, (3,) [m/s].
    acceleration_rows : numpy.ndarray
        Rows over ``(a, alpha)``, (m_a, 6).
    acceleration_limit : numpy.ndarray
        Symmetric bound of each acceleration row, (m_a,) [m/s^2].
    rate_limit : numpy.ndarray
        Bound of the roll, pitch, yaw rate inputs, (3,) [rad/s].
    move_limit : numpy.ndarray
        Largest input increment per control period, (6,) (inf where unlimited).
    """

    pose_rows: np.ndarray
    pose_limit: np.ndarray
    velocity_limit: np.ndarray
    acceleration_rows: np.ndarray
    acceleration_limit: np.ndarray
    rate_limit: np.ndarray
    move_limit: np.ndarray


def _quantity_selector(ny: int, pose_rows: np.ndarray) -> np.ndarray:
    """T: outputs -> constrained quantities (pose rows, then translational velocities)."""
    pose_of_output = np.zeros((6, ny))
    pose_of_output[0:3, POSITIONS] = np.eye(3)
    pose_of_output[3:6, ANGLES] = np.eye(3)
    velocity_of_output = np.zeros((3, ny))
    velocity_of_output[:, VELOCITIES] = np.eye(3)
    return np.vstack([pose_rows @ pose_of_output, velocity_of_output])


class CondensedQP:
    """Matrices and per-step vectors of the MPC's QP.

    Parameters
    ----------
    prediction : Prediction
        Condensed prediction model.
    weights : MpcWeights
        Cost weights.
    bounds : QPBounds
        Limits to enforce.
    steps : numpy.ndarray
        Constrained prediction steps (1-based).
    slack_weight : float
        rho, penalty on the slack (a fraction of the limits).
    period_s : float
        Control period (turns moves into angular accelerations) [s].
    """

    def __init__(
        self,
        prediction: Prediction,
        weights: MpcWeights,
        bounds: QPBounds,
        steps: np.ndarray,
        slack_weight: float,
        period_s: float,
    ) -> None:
        self.prediction = prediction
        self.bounds = bounds
        self.steps = np.asarray(steps)
        np_, ny, n_aug = prediction.free.shape
        nu = prediction.inputs.shape[1]
        nd = prediction.n_decisions
        moves = prediction.moves
        q = np.concatenate([weights.perceived, weights.position[:3], weights.velocity, weights.position[3:]])
        q_bar = np.tile(q, np_) / np_
        lam_bar = np.tile(np.asarray(weights.input, dtype=float), np_) / np_
        gam = np.tile(np.asarray(weights.input_rate, dtype=float), len(moves))

        phi = prediction.forced.reshape(np_ * ny, nd)
        free = prediction.free.reshape(np_ * ny, n_aug)
        inputs = prediction.inputs.reshape(np_ * nu, nd)
        weighted_phi = q_bar[:, None] * phi  # Q_bar Phi
        hessian_moves = 2.0 * (phi.T @ weighted_phi + inputs.T @ (lam_bar[:, None] * inputs) + np.diag(gam))

        selector = _quantity_selector(ny, bounds.pose_rows)
        quantity_limit = np.concatenate([bounds.pose_limit, bounds.velocity_limit])
        selector = selector / quantity_limit[:, None]  # rows in fractions of their limit
        self.n_quantities = selector.shape[0]
        self.n_moves = nd
        self.n = nd + 1
        self.hessian = np.zeros((self.n, self.n))
        self.hessian[:nd, :nd] = 0.5 * (hessian_moves + hessian_moves.T)
        self.hessian[nd, nd] = 2.0 * slack_weight

        # linear term f = G_x x_a + G_u u_prev - G_r r
        self.gain_state = 2.0 * weighted_phi.T @ free
        self.gain_input = 2.0 * (inputs.T * lam_bar) @ np.tile(np.eye(nu), (np_, 1))
        perceived_rows = np.zeros((np_, ny), dtype=bool)
        perceived_rows[:, PERCEIVED] = True
        self.gain_preview = 2.0 * weighted_phi[perceived_rows.ravel()].T  # (nd, Np*6)
        self.gain_reference = self.gain_preview @ np.tile(np.eye(PERCEIVED.stop), (np_, 1))  # held reference

        # quantity rows at the constrained steps, with the shared slack
        sel_forced = np.einsum("qy,jyd->jqd", selector, prediction.forced[self.steps - 1])
        sel_free = np.einsum("qy,jya->jqa", selector, prediction.free[self.steps - 1])
        n_steps = len(self.steps)
        state_rows = np.zeros((n_steps * self.n_quantities, self.n))
        state_rows[:, :nd] = sel_forced.reshape(-1, nd)
        state_rows[:, nd] = -1.0
        self.state_free = sel_free.reshape(-1, n_aug)
        self.state_limit = np.ones(n_steps * self.n_quantities)

        # input rows at the moves: acceleration rows over (a, du_rot / Ts), then the rates
        acc_a, acc_alpha = bounds.acceleration_rows[:, :3], bounds.acceleration_rows[:, 3:]
        blocks, limits = [], []
        for i, m in enumerate(moves):
            at_move = prediction.inputs[m]  # u(k+m) = u_prev + at_move @ dU
            rot_move = np.zeros((3, nd))
            rot_move[:, i * nu + 3 : i * nu + 6] = np.eye(3)
            blocks.append(acc_a @ at_move[:3] + (acc_alpha / period_s) @ rot_move)
            blocks.append(at_move[3:])
            limits += [bounds.acceleration_limit, bounds.rate_limit]
        move_rows = np.zeros((sum(b.shape[0] for b in blocks), self.n))
        move_rows[:, :nd] = np.vstack(blocks)
        per_move = np.zeros((acc_a.shape[0] + 3, nu))  # how u_prev enters each move's rows
        per_move[: acc_a.shape[0], :3] = acc_a
        per_move[acc_a.shape[0] :, 3:] = np.eye(3)
        self.move_offset = np.tile(per_move, (len(moves), 1))  # move-row bounds shift by this @ u_prev
        self._move_limit = np.concatenate(limits)
        self.row_limit = np.concatenate([self.state_limit, self._move_limit])  # symmetric row bounds

        self.n_state_rows = state_rows.shape[0]
        self.rows = np.vstack([state_rows, move_rows])
        self.x_upper = np.concatenate([np.tile(bounds.move_limit, len(moves)), [np.inf]])
        self.x_lower = -self.x_upper

    def linear_term(self, x_aug: np.ndarray, u_prev: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """The vector f of this step.

        Parameters
        ----------
        x_aug : numpy.ndarray
            Augmented state ``[dx(k); y(k)]``.
        u_prev : numpy.ndarray
            Input applied in the previous period, (6,).
        reference : numpy.ndarray
            Perceived-channel reference: (6,) held over the horizon, or (Np, 6) preview.

        Returns
        -------
        numpy.ndarray
            f, (n,).
        """
        f = np.zeros(self.n)
        if reference.ndim == 1:
            ref_term = self.gain_reference @ reference
        else:
            ref_term = self.gain_preview @ reference.ravel()
        f[: self.n_moves] = self.gain_state @ x_aug + self.gain_input @ u_prev - ref_term
        return f

    def row_bounds(self, x_aug: np.ndarray, u_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the general rows for this step."""
        free = self.state_free @ x_aug
        offset = self.move_offset @ u_prev
        lower = np.concatenate([-self.state_limit - free, -self._move_limit - offset])
        upper = np.concatenate([self.state_limit - free, self._move_limit - offset])
        return lower, upper
