"""The platform plant: the MuJoCo rig driven by position servos, one control period at a time.

Usage, as the closed loop in :mod:`scenarios.loop` does it::

    plant = PlatformPlant(PlantConfig())
    state = plant.reset()
    for k in range(n):
        report = plant.command(pose_setpoint, pose_rate)   # clamped, reported
        state = plant.step()                               # 10 x 1 ms of physics

Conventions: SI units and radians; ISO 8855 axes (x forward, y left, z up); poses are
``(x, y, z, roll, pitch, yaw)`` with Z-Y'-X'' Euler angles (yaw, then pitch, then roll);
the eye-point accelerometer reads the specific force ``f = a - g`` in the cockpit frame,
so it reads ``f_z = +9.81`` at rest.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from platform_model.build import build_model
from platform_model.config import PlantConfig
from platform_model.kinematics import _INVERSE_FRAME, RigKinematics
from platform_model.limits import TABLE_1, WorkspaceLimits
from platform_model.rig import ACTUATORS, DOF_JOINTS, JACKS, MOVING_BODIES, SENSORS
from platform_model.workspace import ClampReport, WorkspaceClamp


class PlantState(NamedTuple):
    """Measured state of the platform at the end of a control period.

    Parameters
    ----------
    time_s : float
        Simulated time [s].
    pose : numpy.ndarray
        DOF pose (x, y, z, roll, pitch, yaw), (6,) [m, rad], from the joint encoders.
    pose_rate : numpy.ndarray
        Time derivative of the pose, (6,) [m/s, rad/s] (the Euler-angle rates for the angles).
    acceleration : numpy.ndarray
        Second derivative of the pose, (6,) [m/s^2, rad/s^2].
    actuator_position : numpy.ndarray
        Actuator coordinates (surge, sway [m], yaw [rad], jack extensions [m]), (6,).
    actuator_force : numpy.ndarray
        Actuator forces, (6,) [N or N m].
    eye_specific_force : numpy.ndarray
        Accelerometer at the eye point, cockpit frame, (3,) [m/s^2]; +9.81 on z at rest.
    eye_angular_velocity : numpy.ndarray
        Gyro at the eye point, cockpit frame, (3,) [rad/s].
    eye_orientation : numpy.ndarray
        Cockpit orientation in the ground frame, quaternion (w, x, y, z), (4,).
    """

    time_s: float
    pose: np.ndarray
    pose_rate: np.ndarray
    acceleration: np.ndarray
    actuator_position: np.ndarray
    actuator_force: np.ndarray
    eye_specific_force: np.ndarray
    eye_angular_velocity: np.ndarray
    eye_orientation: np.ndarray


_UNCLAMPED = np.zeros(6, dtype=bool)
_UNCLAMPED.flags.writeable = False


def _hermite_basis(substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite basis at the starts of the physics substeps of one period, (substeps, 4),
    and its first and second derivatives in the normalised time (divided by ``T`` and
    ``T^2`` they give the velocity and the acceleration).

    At the starts: a physics step computes its forces from the state at its start, so the
    reference it is given must be that moment's (taking the ends put the velocity
    feedforward ``kv a dt`` ahead: +18 % acceleration at each acceleration step).
    """
    tau = np.arange(0, substeps) / substeps
    value = np.stack(
        [
            2 * tau**3 - 3 * tau**2 + 1,  # q0
            tau**3 - 2 * tau**2 + tau,  # T * v0
            -2 * tau**3 + 3 * tau**2,  # q1
            tau**3 - tau**2,  # T * v1
        ],
        axis=1,
    )
    slope = np.stack(
        [6 * tau**2 - 6 * tau, 3 * tau**2 - 4 * tau + 1, 6 * tau - 6 * tau**2, 3 * tau**2 - 2 * tau], axis=1
    )
    curvature = np.stack([12 * tau - 6, 6 * tau - 4, 6 - 12 * tau, 6 * tau - 2], axis=1)
    return value, slope, curvature


class PlatformPlant:
    """The MuJoCo rig with its servos, advanced one control period at a time.

    Parameters
    ----------
    config : PlantConfig
        Physics step, control period, transport delay, margins.
    limits : WorkspaceLimits
        Workspace (Table 1 by default).

    Notes
    -----
    A pose setpoint is turned into actuator targets by inverse kinematics. Within a
    control period the servo targets are interpolated between the previous and the new
    actuator targets at every physics step: a cubic Hermite curve when the pose rate at
    the end of the period is given (velocity continuous across periods), else a straight
    line. With ``PlantConfig.feedforward`` the targets also carry the drives'
    inverse-dynamics feedforward. The transport delay is MuJoCo's own actuator delay; when it
    is at least one control period, a period's physics is one ``mj_step(nstep=substeps)``
    and its targets are written into the delay lines afterwards (they are first read later).
    """

    def __init__(self, config: PlantConfig = PlantConfig(), limits: WorkspaceLimits = TABLE_1) -> None:
        self.config = config
        self.limits = limits
        self.model, self.design = build_model(config, limits)
        self.data = mujoco.MjData(self.model)
        self.kinematics = RigKinematics(self.design.geometry)
        self.workspace = WorkspaceClamp(limits, self.kinematics, self.design.half_stroke_m)
        model = self.model
        self._home = model.key("home").id
        self._qpos = np.array([model.joint(j).qposadr[0] for j in DOF_JOINTS.values()])
        self._dof = np.array([model.joint(j).dofadr[0] for j in DOF_JOINTS.values()])
        if sorted(self._qpos) != list(range(model.nq)) or sorted(self._dof) != list(range(model.nv)):
            raise ValueError("rig.xml must have the six DOF joints as its only joints (the pose coordinates)")
        self._actuators = np.array([model.actuator(a).id for a in ACTUATORS])
        self._ctrl_low = model.actuator_ctrlrange[self._actuators, 0].copy()
        self._ctrl_high = model.actuator_ctrlrange[self._actuators, 1].copy()
        adr = {key: int(model.sensor(name).adr[0]) for key, name in SENSORS.items()}
        # the eye sensors sit next to each other (specific force, angular velocity, orientation):
        # one copy, three views
        start = adr["specific_force"]
        if [adr["angular_velocity"], adr["orientation"]] != [start + 3, start + 6]:
            raise ValueError("rig.xml must list the eye sensors together: accelerometer, gyro, framequat")
        self._sensor_span = slice(start, start + 10)
        if list(self._actuators) != list(range(model.nu)):
            raise ValueError("rig.xml must declare only the actuators of platform_model.rig.ACTUATORS, in that order")
        self._bodies = np.array([model.body(b).id for b in MOVING_BODIES])
        self._leg_sites = np.array([[model.site(f"{j}_base").id, model.site(f"{j}_top").id] for j in JACKS])
        self._substeps = config.substeps
        # the Hermite curve's value, velocity and acceleration at the substeps from one product
        # with the knots (q0, v0, q1, v1): the period is folded into the basis
        value, slope, curvature = _hermite_basis(self._substeps)
        period = config.control_period_s
        knot_scale = np.array([1.0, period, 1.0, period])
        # the targets as one product: [value, velocity, acceleration, 1] of the curve at the substeps
        # (substeps, 13) on the stacked knots [K; K kv/kp; K M_a/kp; c_a/kp] (13, 6), K = (q0, v0, q1, v1):
        # the feedforward is linear in the knots, so it is folded into them (4 rows each, not 10)
        self._curve = np.hstack(
            [value * knot_scale, slope / period * knot_scale, curvature / period**2 * knot_scale,
             np.ones((self._substeps, 1))]
        )
        self._kp = model.actuator_gainprm[self._actuators, 0].copy()
        self._kv = -model.actuator_biasprm[self._actuators, 2]
        self._mass = np.zeros((model.nv, model.nv))
        self._joint_order = np.argsort(self._qpos)  # qpos = pose[_joint_order]
        # J^-1 with its rows in the joints' order, built in place: the frame (surge, sway, yaw) and
        # the rows of z, roll and pitch
        self._joint_inverse_frame = _INVERSE_FRAME[self._joint_order]
        self._jack_rows = tuple(int(self._qpos[dof]) for dof in (2, 3, 4))
        self._compliance = 1.0 / self._kp
        self._damping = self._kv * self._compliance  # kv / kp [s]
        self._reference_data = mujoco.MjData(model)  # the rig at the setpoint (feedforward)
        self._targets = np.zeros((self._substeps, len(ACTUATORS)))
        self._stacked_knots = np.zeros((13, len(ACTUATORS)))
        self._sensor_flag = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self._last_target = np.zeros(len(ACTUATORS))
        self._last_rate = np.zeros(len(ACTUATORS))
        self._late_write = self._history_layout(config)

    def _history_layout(self, config: PlantConfig) -> tuple[int, np.ndarray] | None:
        """Where the servo targets of a period sit in MuJoCo's delay lines, when they can be
        written there after the period's physics instead of into ``ctrl`` before each substep.

        That is exact when the transport delay is at least one control period: a sample pushed
        in a period is then first read in a later one (the reads lag by ``delay_steps - 0.5``
        physics steps). MuJoCo keeps each actuator's line as ``[user, cursor, times (nsample),
        values (nsample)]`` in ``data.history``, the cursor on the newest sample. Returns the
        first actuator's cursor address and, for each cursor value, the addresses of the
        period's samples, (nsample, actuators, substeps); or None (the targets then go into
        ``ctrl`` substep by substep).
        """
        model = self.model
        samples = model.actuator_history[self._actuators, 0]
        addresses = model.actuator_historyadr[self._actuators]
        if config.delay_steps < self._substeps or (addresses < 0).any() or len(set(samples.tolist())) != 1:
            return None
        n = int(samples[0])
        ring = np.arange(n)[:, None, None] + np.arange(1 - self._substeps, 1)  # cursor, then substeps
        return int(addresses[0]) + 1, (addresses + 2 + n)[:, None] + ring % n

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return self._substeps

    def reset(self) -> PlantState:
        """Put the rig at rest in its neutral ``home`` pose and return the measured state."""
        model, data = self.model, self.data
        mujoco.mj_resetDataKeyframe(model, data, self._home)
        for actuator in self._actuators:
            samples = model.actuator_history[actuator, 0]
            if samples:  # the delay line starts full of the neutral setpoint
                mujoco.mj_initCtrlHistory(model, data, actuator, None, np.full((samples, 1), data.ctrl[actuator]))
        mujoco.mj_forward(model, data)
        self._last_target = self.data.ctrl[self._actuators].copy()
        self._last_rate = np.zeros(len(ACTUATORS))
        self._targets[:] = self._last_target
        return self.state

    def command(self, pose: np.ndarray, pose_rate: np.ndarray | None = None) -> ClampReport:
        """Set the pose setpoint for the end of the next control period.

        Parameters
        ----------
        pose : numpy.ndarray
            Pose setpoint (x, y, z, roll, pitch, yaw), (6,) [m, rad].
        pose_rate : numpy.ndarray, optional
            Pose rate at the end of the period, (6,) [m/s, rad/s]. When given, the servo
            targets follow a cubic Hermite curve; otherwise a straight line.

        Returns
        -------
        ClampReport
            What the workspace clamp changed (the plant never passes an out-of-range
            target to the servos silently).
        """
        pose = np.asarray(pose, dtype=float)
        target, jacobian = self.kinematics.evaluate(pose) if pose.shape == (6,) else (None, None)
        clamped = not (target is not None and self.workspace.contains(pose.tolist(), target[3:].tolist()))
        if clamped:
            report = self.workspace.clamp(pose)  # raises on a non-finite pose
            target, jacobian = self.kinematics.evaluate(report.applied)
        else:
            report = ClampReport(pose.copy(), pose.copy(), _UNCLAMPED, False)  # nothing to clamp
        period = self.config.control_period_s
        if pose_rate is None:
            rate = (target - self._last_target) / period
            start_rate = rate
        else:
            pose_rate = np.asarray(pose_rate, dtype=float)
            if pose_rate.shape != (6,) or not math.isfinite(sum(pose_rate.tolist())):  # inf - inf is nan
                raise ValueError(f"pose rate must be a finite 6-vector, got {pose_rate!r}")
            if clamped:
                pose_rate = np.where(report.position_clamped, 0.0, pose_rate)
            rate = jacobian @ pose_rate
            start_rate = self._last_rate
        stacked = self._stacked_knots
        stacked[0], stacked[1], stacked[2], stacked[3] = self._last_target, start_rate, target, rate
        targets = self._targets
        if self.config.feedforward:
            self._feedforward(report.applied, rate, jacobian)
            np.matmul(self._curve, stacked, out=targets)
        else:
            np.matmul(self._curve[:, :4], stacked[:4], out=targets)
        np.minimum(np.maximum(targets, self._ctrl_low, out=targets), self._ctrl_high, out=targets)
        self._last_target = target
        self._last_rate = rate
        return report

    def _feedforward(self, pose: np.ndarray, actuator_rate: np.ndarray, jacobian: np.ndarray) -> None:
        """The inverse-dynamics feedforward (:class:`PlantConfig`), folded into the knots: rows
        4 to 12 of the stacked knots, from the knots in rows 0 to 3.

        The dynamics are evaluated at the setpoint, not at the measured state: the drives
        act on this setpoint one transport delay from now, when the rig is there.

        Parameters
        ----------
        pose : numpy.ndarray
            The pose setpoint at the end of the period, (6,) [m, rad].
        actuator_rate : numpy.ndarray
            The actuator target rates there, (6,) [m/s, rad/s].
        jacobian : numpy.ndarray
            d(actuator lengths)/d(pose) there, (6, 6).

        Notes
        -----
        The target offset per substep is ``(kv v + J^-T (M J^-1 a + c)) / kp`` [m, rad], ``v``
        and ``a`` the curve's velocity and acceleration there: ``J^-T M J^-1`` is the mass
        matrix in actuator coordinates and ``c`` the Coriolis and centrifugal forces of the DOF
        joints (gravity is compensated on the moving bodies). ``v`` and ``a`` are the knots
        through the curve's derivatives, so the rows written are ``K kv/kp``, ``K M_a/kp`` and
        ``c_a/kp`` (``K`` the four knots).
        """
        # f_a = J^-T (M J^-1 a + c) = M_a a + c_a, in the joints' order (the rows of J^-1 permuted)
        model, ref, order = self.model, self._reference_data, self._joint_order
        inverse = self._joint_inverse_frame.copy()
        z, roll, pitch = self._jack_rows
        inverse[z, 3:], inverse[roll, 3:], inverse[pitch, 3:] = self.kinematics.jack_inverse(jacobian)
        ref.qpos[:] = pose[order]  # the DOF joints are the pose coordinates
        ref.qvel[:] = inverse @ actuator_rate
        mujoco.mj_fwdPosition(model, ref)
        mujoco.mj_fwdVelocity(model, ref)
        mujoco.mj_fullM(model, ref, self._mass)
        stacked = self._stacked_knots
        knots = stacked[:4]
        np.multiply(knots, self._damping, out=stacked[4:8])
        scaled = inverse * self._compliance  # J^-1 with its columns over kp
        np.matmul(knots, inverse.T @ (self._mass @ scaled), out=stacked[8:12])  # K M_a / kp
        np.matmul(scaled.T, ref.qfrc_bias - ref.qfrc_gravcomp, out=stacked[12])  # c_a / kp

    def step(self) -> PlantState:
        """Advance the physics by one control period and return the measured state."""
        model, data, ctrl, options = self.model, self.data, self.data.ctrl, self.model.opt
        # sensors are read once per period: skip them in the substeps, compute them at the end
        flags = options.disableflags
        options.disableflags = flags | self._sensor_flag
        # The first substep starts from the state the last mj_forward (end of the last period, or
        # reset) evaluated: its position and velocity stages stand, mj_step2 does the rest
        # (actuation, acceleration, integration) - the same arithmetic as mj_step, bit for bit.
        try:
            if self._late_write is None:
                ctrl[:] = self._targets[0]  # actuator order = ACTUATORS (checked at construction)
                mujoco.mj_step2(model, data)
                for target in self._targets[1:]:
                    ctrl[:] = target
                    mujoco.mj_step(model, data)
            else:  # the period's targets are read only after it: write them into the delay lines after
                cursor, addresses = self._late_write
                mujoco.mj_step2(model, data)
                if self._substeps > 1:
                    mujoco.mj_step(model, data, nstep=self._substeps - 1)
                history = data.history
                history[addresses[int(history[cursor])]] = self._targets.T
                ctrl[:] = self._targets[-1]
        finally:
            options.disableflags = flags
        self._targets[:] = self._last_target  # hold if no new command arrives
        mujoco.mj_forward(model, data)  # sensors and accelerations of the final state
        return self.state

    @property
    def state(self) -> PlantState:
        """Measured state now."""
        data = self.data
        eye = data.sensordata[self._sensor_span].copy()
        dof = self._dof  # take, not fancy indexing: the same copy for less (this runs every period)
        return PlantState(  # positional, in the field order: time, pose, rate, acceleration, actuators, eye
            data.time,
            data.qpos.take(self._qpos),
            data.qvel.take(dof),
            data.qacc.take(dof),
            data.actuator_length.copy(),  # the rig's only actuators (checked at construction)
            data.actuator_force.copy(),
            eye[0:3],
            eye[3:6],
            eye[6:10],
        )

    def body_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground-frame poses of the moving bodies of :data:`~platform_model.rig.MOVING_BODIES`.

        Returns
        -------
        position : numpy.ndarray
            Body origins, (n, 3) [m].
        quaternion : numpy.ndarray
            Body orientations (w, x, y, z), (n, 4).
        """
        return self.data.xpos[self._bodies].copy(), self.data.xquat[self._bodies].copy()

    def jack_legs(self) -> np.ndarray:
        """Base and top anchor of each jack in the ground frame, (3, 2, 3) [m]."""
        return self.data.site_xpos[self._leg_sites].copy()
