"""The motion reference point: where cueing happens, and its link to the platform DOFs.

Cueing algorithms plan the motion of a point fixed to the cockpit, normally the driver's
eye (where the vestibular model sits), not of the joints. The rig rotates about the pivot
of its tilt column, 0.8 m below the eye, so a tilt alone would swing the eye on an arc and
add a tangential acceleration to the cue. Planning at the eye removes that: the platform's
translations compensate the swing.

For a reference point at offset ``r`` from the pivot (cockpit frame), with the cockpit
orientation ``R = Rz(yaw) Ry(pitch) Rx(roll)``, both poses share the angles and::

    p_dof = p_ref - (R r - r)                 (displacement of the pivot from neutral)
    v_dof = v_ref - omega x (R r)             (omega: angular velocity, ground frame)
"""

from __future__ import annotations

import math

import numpy as np

from platform_model.limits import CoupledLimit, ReferenceWorkspace, WorkspaceLimits


def _rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def angular_velocity(angles: np.ndarray, euler_rates: np.ndarray) -> np.ndarray:
    """Ground-frame angular velocity from Z-Y'-X'' Euler angles and their rates [rad/s]."""
    _, pitch, yaw = angles
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    d_roll, d_pitch, d_yaw = euler_rates
    return np.array([d_roll * cy * cp - d_pitch * sy, d_roll * sy * cp + d_pitch * cy, d_yaw - d_roll * sp])


class ReferencePoint:
    """A point fixed to the cockpit whose motion the cueing algorithms plan.

    Parameters
    ----------
    offset : numpy.ndarray
        Position of the point relative to the pivot, cockpit frame, (3,) [m]. Zero makes
        the reference point the pivot (the transforms are then the identity).
    """

    def __init__(self, offset: np.ndarray) -> None:
        self.offset = np.asarray(offset, dtype=float).copy()

    def _swing(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lever = _rotation(*angles) @ self.offset
        return lever - self.offset, lever

    def to_dof(self, pose: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference-point pose and rate -> DOF pose and rate.

        Parameters
        ----------
        pose, rate : numpy.ndarray
            Reference-point pose (6,) [m, rad] and its rate (6,) [m/s, rad/s].

        Returns
        -------
        tuple of numpy.ndarray
            DOF pose and rate.
        """
        shift, lever = self._swing(pose[3:])
        out_pose = np.array(pose, dtype=float)
        out_rate = np.array(rate, dtype=float)
        out_pose[:3] -= shift
        out_rate[:3] -= np.cross(angular_velocity(pose[3:], rate[3:]), lever)
        return out_pose, out_rate

    def from_dof(self, pose: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """DOF pose and rate -> reference-point pose and rate (inverse of :meth:`to_dof`)."""
        shift, lever = self._swing(pose[3:])
        out_pose = np.array(pose, dtype=float)
        out_rate = np.array(rate, dtype=float)
        out_pose[:3] += shift
        out_rate[:3] += np.cross(angular_velocity(pose[3:], rate[3:]), lever)
        return out_pose, out_rate

    def linear_map(self) -> np.ndarray:
        """(6, 6) matrix T with ``dof_pose ~= T @ reference_pose`` near neutral.

        The same matrix maps ``(a, alpha)`` of the reference point to the DOF
        accelerations (centripetal terms dropped).
        """
        rx, ry, rz = self.offset
        t = np.eye(6)
        t[0, 4], t[0, 5] = -rz, ry
        t[1, 3], t[1, 5] = rz, -rx
        t[2, 3], t[2, 4] = -ry, rx
        return t

    def workspace(self, limits: WorkspaceLimits, dof_rows: CoupledLimit | None = None) -> ReferenceWorkspace:
        """The workspace in reference-point coordinates, linearised at neutral.

        Parameters
        ----------
        limits : WorkspaceLimits
            Table 1 (limits of the DOFs).
        dof_rows : CoupledLimit, optional
            Extra rows over the DOF pose (the jack strokes).

        Returns
        -------
        ReferenceWorkspace
            Pose rows (DOF positions and strokes), acceleration rows (DOF accelerations),
            and the velocity and angular bounds.
        """
        return ReferenceWorkspace.linearised(limits, self.linear_map(), dof_rows)
