"""The safety envelope between any cueing algorithm and the plant.

Whatever the algorithm sends, the setpoint that reaches the servos is finite, inside the
Table 1 position ranges and the jack strokes, and its velocity and acceleration stay
inside Table 1. Per DOF and control period, the envelope moves its own setpoint (a double
integrator sampled at the control period) toward the requested pose:

1. requested velocity: the gap ``e = p_req - p`` is closed at ``e / T``, but no faster,
   relative to the request's own motion (its step since the last request, when that is a
   feasible speed), than what still stops on the request: a smooth request passes
   unchanged, a jump is approached without overshoot;
2. acceleration limit: ``|v_new - v| <= a_max T``; velocity limit: ``|v_new| <= v_max``;
3. braking distance: toward each end of the range, ``v_new`` stays small enough to stop
   inside it (discrete form ``-b T / 2 + sqrt((b T / 2)^2 + 2 b d)`` with ``b = 0.85 a_max``:
   the last steps of a sampled stop need up to 10 % more than ``b``);
4. jack strokes, best effort: the same braking bound on each jack's extension rate
   (through the jack Jacobian; a violating heave/roll/pitch velocity gets the least-norm
   correction that meets it), then the acceleration limit again;
5. ``p_new = p + v_new T``; a pose still outside a stroke is scaled toward neutral, the
   last resort that guarantees the strokes, and reported.

The limits are those of the setpoint; the servos following it add a little (a step of
setpoint acceleration is overshot by up to 7 %), hence ``acceleration_fraction`` below 1.

A request that is already inside the envelope passes unchanged (pose and rate); every
other step is an *intervention*, counted per DOF. On a **fault** - a non-finite request,
the algorithm holding its pose for ``hold_fault_s`` (it only holds when its solver keeps
failing), or the source ending - the envelope latches and returns the platform to neutral
by the same law with the target neutral and ``return_fraction`` of the Table 1 velocity
and acceleration: a trapezoidal-velocity move that stops at neutral. The reason is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platform_model.limits import WorkspaceLimits
from platform_model.workspace import WorkspaceClamp
from scenarios.errors import InputError


_BRAKING_SHARE = 0.85
"""Share of the acceleration limit planned for braking before the end of a range [-]."""


@dataclass(frozen=True)
class EnvelopeConfig:
    """Settings of the safety envelope.

    Parameters
    ----------
    position_fraction : float
        Fraction of each Table 1 position range the setpoints may use [-].
    velocity_fraction : float
        Fraction of each Table 1 velocity limit [-].
    acceleration_fraction : float
        Fraction of each Table 1 acceleration limit [-].
    return_fraction : float
        Fraction of the velocity and acceleration limits used to return to neutral after
        a fault [-].
    hold_fault_s : float
        An algorithm that holds its pose (status HOLD) this long is a fault [s].
    """

    position_fraction: float = 1.0
    velocity_fraction: float = 1.0
    acceleration_fraction: float = 0.93  # the servos overshoot a setpoint acceleration step by up to 7 %
    return_fraction: float = 0.25
    hold_fault_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("position_fraction", "velocity_fraction", "acceleration_fraction", "return_fraction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 < value <= 1.0):
                raise InputError(f"envelope.{name} must be in (0, 1], got {value!r}")
        if not (math.isfinite(self.hold_fault_s) and self.hold_fault_s > 0):
            raise InputError(f"envelope.hold_fault_s must be > 0, got {self.hold_fault_s!r}")


@dataclass(frozen=True)
class EnvelopeOutput:
    """The setpoint the envelope lets through, and what it did.

    Parameters
    ----------
    pose : numpy.ndarray
        DOF pose setpoint, (6,) [m, rad].
    rate : numpy.ndarray
        Its rate, (6,) [m/s, rad/s].
    intervened : numpy.ndarray
        Per DOF, whether the envelope changed the request, (6,) bool.
    stroke_limited : bool
        Whether heave, roll and pitch were scaled back to the jack strokes.
    fault : str or None
        The latched fault, if any (the platform is then returning to neutral).
    """

    pose: np.ndarray
    rate: np.ndarray
    intervened: np.ndarray
    stroke_limited: bool
    fault: str | None


class SafetyEnvelope:
    """Limits every setpoint to the platform envelope; returns to neutral on a fault.

    Parameters
    ----------
    config : EnvelopeConfig
        Fractions of Table 1 and fault settings.
    limits : WorkspaceLimits
        Table 1.
    clamp : WorkspaceClamp
        The plant's position and stroke clamp (for the coupled jack strokes).
    period_s : float
        Control period [s].
    """

    def __init__(self, config: EnvelopeConfig, limits: WorkspaceLimits, clamp: WorkspaceClamp, period_s: float) -> None:
        self.config = config
        self._position = config.position_fraction * limits.position
        self._velocity = config.velocity_fraction * limits.velocity
        self._acceleration = config.acceleration_fraction * limits.acceleration
        self._clamp = clamp
        self._period = period_s
        self._hold_steps = max(1, int(round(config.hold_fault_s / period_s)))
        self.reset(np.zeros(6))

    @property
    def fault(self) -> str | None:
        """The latched fault, or None."""
        return self._fault

    def reset(self, pose: np.ndarray) -> None:
        """Start at rest at ``pose`` with no fault."""
        self._pose = np.asarray(pose, dtype=float).copy()
        self._rate = np.zeros(6)
        self._last_request = self._pose.copy()
        self._fault: str | None = None
        self._holding = 0

    def trip(self, reason: str) -> None:
        """Latch a fault (the first reason is kept) and start the return to neutral."""
        if self._fault is None:
            self._fault = reason

    def _brake_jacks(self, velocity: np.ndarray, brake: float) -> tuple[np.ndarray, bool]:
        """Heave, roll and pitch velocities such that every jack can still stop in its stroke."""
        kinematics, stroke, t = self._clamp.kinematics, self._clamp.half_stroke_m, self._period
        extension = kinematics.jack_extensions(self._pose)
        jacobian = kinematics.jacobian(self._pose)[3:, 2:5]  # jack rates per (z, roll, pitch) rates
        half = 0.5 * brake * t
        up = -half + np.sqrt(half**2 + 2.0 * brake * np.maximum(stroke - extension, 0.0))
        down = half - np.sqrt(half**2 + 2.0 * brake * np.maximum(stroke + extension, 0.0))
        column = velocity[2:5].copy()
        braked = False
        for _ in range(3):  # at most three jacks can bind
            rates = jacobian @ column
            over = (rates > up + 1e-12) | (rates < down - 1e-12)
            if not over.any():
                break
            braked = True
            rows = jacobian[over]
            excess = rows @ column - np.where(rates > up, up, down)[over]
            column -= rows.T @ np.linalg.solve(rows @ rows.T, excess)
        out = velocity.copy()
        out[2:5] = column
        return out, braked

    def filter(self, pose: np.ndarray, rate: np.ndarray, holding: bool = False) -> EnvelopeOutput:
        """Let one request through, limited.

        Parameters
        ----------
        pose, rate : numpy.ndarray
            Requested DOF pose (6,) [m, rad] and rate (6,) [m/s, rad/s].
        holding : bool
            The algorithm reports that it is holding (its solver keeps failing).

        Returns
        -------
        EnvelopeOutput
            The setpoint for the plant and the interventions.
        """
        pose = np.asarray(pose, dtype=float)
        rate = np.asarray(rate, dtype=float)
        self._holding = self._holding + 1 if holding else 0
        if self._holding >= self._hold_steps:
            self.trip(f"the cueing algorithm held its pose for {self.config.hold_fault_s} s (repeated solver failures)")
        if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(rate))):
            self.trip("non-finite setpoint from the cueing algorithm")
        t = self._period
        if self._fault is None:
            accel, speed = self._acceleration, self._velocity
            goal = pose
            goal_rate = np.clip((pose - self._last_request) / t, -speed, speed)
        else:  # toward neutral, to stop there
            goal, goal_rate = np.zeros(6), np.zeros(6)
            accel = self.config.return_fraction * self._acceleration
            speed = self.config.return_fraction * self._velocity
        if np.all(np.isfinite(pose)):
            self._last_request = pose.copy()
        # Close the gap to the goal no faster than what still stops on it, relative to the
        # goal's own motion (its step since the last request, if that is a feasible speed):
        # a smooth request passes as is, a jump is approached without overshoot.
        gap = goal - self._pose
        closing = gap / t - goal_rate
        brake = _BRAKING_SHARE * accel  # the sampled stop needs up to 10 % more in its last steps
        half = 0.5 * brake * t
        stop = -half + np.sqrt(half**2 + 2.0 * brake * np.abs(gap))
        v_req = goal_rate + np.sign(closing) * np.minimum(np.abs(closing), stop)
        v_new = np.clip(v_req, self._rate - accel * t, self._rate + accel * t)
        v_new = np.clip(v_new, -speed, speed)
        room_up = np.maximum(self._position - self._pose, 0.0)
        room_down = np.maximum(self._position + self._pose, 0.0)
        v_new = np.minimum(v_new, -half + np.sqrt(half**2 + 2.0 * brake * room_up))
        v_new = np.maximum(v_new, half - np.sqrt(half**2 + 2.0 * brake * room_down))
        v_new, jacks_braked = self._brake_jacks(v_new, brake[2])
        v_new = np.clip(v_new, self._rate - accel * t, self._rate + accel * t)  # best effort on strokes
        target = np.clip(self._pose + v_new * t, -self._position, self._position)
        report = self._clamp.clamp(target)
        stroke_limited = report.stroke_clamped or jacks_braked
        target = report.applied
        v_new = (target - self._pose) / t
        if self._fault is None:
            intervened = np.abs(target - pose) > 1e-9 * np.maximum(1.0, np.abs(pose))
            target = np.where(intervened, target, pose)  # untouched requests pass bit for bit
            out_rate = np.where(intervened, v_new, rate)
        else:
            intervened = np.ones(6, dtype=bool)
            out_rate = v_new
        self._pose, self._rate = target, v_new
        return EnvelopeOutput(target.copy(), out_rate, intervened, stroke_limited, self._fault)
