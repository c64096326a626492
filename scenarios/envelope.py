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
        # plain floats: the envelope runs every control period on 6-vectors, where scalar
        # arithmetic is several times faster than numpy's per-call overhead
        self._position = [config.position_fraction * float(v) for v in limits.position]
        self._velocity = [config.velocity_fraction * float(v) for v in limits.velocity]
        self._acceleration = [config.acceleration_fraction * float(v) for v in limits.acceleration]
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
        self._pose = [float(v) for v in pose]
        self._rate = [0.0] * 6
        self._last_request = list(self._pose)
        self._fault: str | None = None
        self._holding = 0

    def trip(self, reason: str) -> None:
        """Latch a fault (the first reason is kept) and start the return to neutral."""
        if self._fault is None:
            self._fault = reason

    def _brake_jacks(self, velocity: list[float], brake: float) -> bool:
        """Reduce the heave, roll and pitch velocities (in place) so that every jack can still
        stop inside its stroke; return whether any had to be reduced."""
        stroke, t = self._clamp.half_stroke_m, self._period
        half = 0.5 * brake * t
        jacks = self._clamp.kinematics.jack_states(self._pose[2], self._pose[3], self._pose[4])
        vz, vr, vp = velocity[2], velocity[3], velocity[4]
        up, down, rates, bind = [], [], [], False
        for e, dz, dr, dp in jacks:
            room_up, room_down = stroke - e, stroke + e
            hi = -half + math.sqrt(half * half + 2.0 * brake * (room_up if room_up > 0.0 else 0.0))
            lo = half - math.sqrt(half * half + 2.0 * brake * (room_down if room_down > 0.0 else 0.0))
            rate = dz * vz + dr * vr + dp * vp
            bind = bind or rate > hi + 1e-12 or rate < lo - 1e-12
            up.append(hi)
            down.append(lo)
            rates.append(rate)
        if not bind:
            return False
        # least-norm correction of (z, roll, pitch) velocity onto the binding jacks (rare path)
        jacobian = np.array([j[1:] for j in jacks])
        up_a, down_a = np.array(up), np.array(down)
        column = np.array(velocity[2:5])
        for _ in range(3):  # at most three jacks can bind
            rates_now = jacobian @ column
            over = (rates_now > up_a + 1e-12) | (rates_now < down_a - 1e-12)
            if not over.any():
                break
            rows = jacobian[over]
            excess = rows @ column - np.where(rates_now > up_a, up_a, down_a)[over]
            column -= rows.T @ np.linalg.solve(rows @ rows.T, excess)
        velocity[2:5] = column.tolist()
        return True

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
        request = np.asarray(pose, dtype=float).tolist()
        request_rate = np.asarray(rate, dtype=float).tolist()
        self._holding = self._holding + 1 if holding else 0
        if self._holding >= self._hold_steps:
            self.trip(f"the cueing algorithm held its pose for {self.config.hold_fault_s} s (repeated solver failures)")
        finite = math.isfinite(sum(request) + sum(request_rate))  # inf - inf and nan give nan
        if not finite:
            self.trip("non-finite setpoint from the cueing algorithm")
        t = self._period
        fault = self._fault is not None
        share = self.config.return_fraction if fault else 1.0
        p, v = self._pose, self._rate
        v_new = [0.0] * 6
        for i in range(6):
            accel = share * self._acceleration[i]
            speed = share * self._velocity[i]
            brake = _BRAKING_SHARE * accel  # the sampled stop needs up to 10 % more in its last steps
            half = 0.5 * brake * t
            # (conditional expressions, not min/max: the builtins cost ten times more here)
            if fault:  # toward neutral, to stop there
                goal, goal_rate = 0.0, 0.0
            else:  # the request, moving at its own feasible speed
                goal = request[i]
                goal_rate = (goal - self._last_request[i]) / t
                goal_rate = speed if goal_rate > speed else -speed if goal_rate < -speed else goal_rate
            # close the gap no faster than what still stops on the goal (relative to its motion)
            gap = goal - p[i]
            closing = gap / t - goal_rate
            stop = -half + math.sqrt(half * half + 2.0 * brake * (gap if gap > 0.0 else -gap))
            want = goal_rate + (closing if -stop <= closing <= stop else stop if closing > 0.0 else -stop)
            # acceleration and velocity limits
            hi, lo = v[i] + accel * t, v[i] - accel * t
            want = hi if want > hi else lo if want < lo else want
            want = speed if want > speed else -speed if want < -speed else want
            # braking distance to each end of the range
            room_up, room_down = self._position[i] - p[i], self._position[i] + p[i]
            up = -half + math.sqrt(half * half + 2.0 * brake * (room_up if room_up > 0.0 else 0.0))
            down = half - math.sqrt(half * half + 2.0 * brake * (room_down if room_down > 0.0 else 0.0))
            v_new[i] = up if want > up else down if want < down else want
        if finite and not fault:
            self._last_request = request
        jacks_braked = self._brake_jacks(v_new, _BRAKING_SHARE * share * self._acceleration[2])
        target = [0.0] * 6
        for i in range(6):  # the acceleration limit again (best effort on strokes), then the range
            step = share * self._acceleration[i] * t
            hi, lo, w = v[i] + step, v[i] - step, v_new[i]
            v_new[i] = hi if w > hi else lo if w < lo else w
            bound, x = self._position[i], p[i] + v_new[i] * t
            target[i] = bound if x > bound else -bound if x < -bound else x
        stroke_clamped = not self._clamp.within_strokes(target)
        if stroke_clamped:  # the last resort
            target = self._clamp.clamp(np.array(target)).applied.tolist()
        intervened = [True] * 6
        out_rate = [0.0] * 6
        for i in range(6):
            v_new[i] = (target[i] - p[i]) / t
            r = request[i]
            if not fault and abs(target[i] - r) <= 1e-9 * (1.0 if -1.0 < r < 1.0 else abs(r)):
                intervened[i] = False
                target[i] = request[i]  # untouched requests pass bit for bit
                out_rate[i] = request_rate[i]
            else:
                out_rate[i] = v_new[i]
        self._pose, self._rate = target, v_new
        return EnvelopeOutput(np.array(target), np.array(out_rate), np.array(intervened), stroke_clamped or jacks_braked, self._fault)
