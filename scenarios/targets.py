"""From vehicle motion to what the driver should feel: scaling, then perception.

Both cueing algorithms get the same scaled target (a fair comparison needs it): the
vehicle stimulus is scaled per channel about rest (gravity is never scaled), then the
target is perceived with the vestibular model, on the whole replay at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cueing.interface import CueReference
from cueing.vestibular import CHANNELS, REST_STIMULUS, VestibularParameters, perceive
from scenarios.errors import InputError
from scenarios.sources.motion import VehicleMotion


@dataclass(frozen=True)
class CueScaling:
    """Per-channel scaling of the vehicle motion into the target motion.

    Parameters
    ----------
    gain : tuple of 6 float
        Scale factor of each channel's deviation from rest, channels ``f_x, f_y, f_z,
        w_x, w_y, w_z`` [-]. ``target = rest + gain * (vehicle - rest)``.
    limit : tuple of 6 float or None
        Optional symmetric limit of each scaled deviation [m/s^2 or rad/s], applied as a
        smooth saturation ``L tanh(x / L)`` (no corners, so no invented high frequencies).
    """

    gain: tuple[float, ...] = (0.3, 0.3, 0.3, 0.3, 0.3, 0.3)
    limit: tuple[float, ...] | None = (1.5, 1.5, 2.0, 0.3, 0.3, 0.5)

    def __post_init__(self) -> None:
        if len(self.gain) != len(CHANNELS) or not all(math.isfinite(g) and 0.0 <= g <= 10.0 for g in self.gain):
            raise InputError(f"scaling.gain needs {len(CHANNELS)} factors in [0, 10], got {self.gain!r}")
        if self.limit is not None and (len(self.limit) != len(CHANNELS) or not all(v > 0 for v in self.limit)):
            raise InputError(f"scaling.limit needs {len(CHANNELS)} positive limits, got {self.limit!r}")

    def apply(self, stimulus: np.ndarray) -> np.ndarray:
        """Scale an (N, 6) stimulus about rest."""
        deviation = (np.asarray(stimulus) - REST_STIMULUS) * np.asarray(self.gain)
        if self.limit is not None:
            limit = np.asarray(self.limit)
            deviation = limit * np.tanh(deviation / limit)
        return REST_STIMULUS + deviation


@dataclass(frozen=True)
class TargetMotion:
    """The vehicle motion, the scaled target and its perception, on the control grid.

    Parameters
    ----------
    time_s : numpy.ndarray
        Control-step times, (N,) [s].
    vehicle : numpy.ndarray
        Vehicle stimulus at the eye point, (N, 6).
    target : numpy.ndarray
        Scaled target stimulus, (N, 6).
    perceived : numpy.ndarray
        Perceived target (relative to rest), (N, 6).
    """

    time_s: np.ndarray
    vehicle: np.ndarray
    target: np.ndarray
    perceived: np.ndarray
    _empty: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)), repr=False)

    @classmethod
    def build(
        cls, motion: VehicleMotion, period_s: float, scaling: CueScaling, vestibular: VestibularParameters = VestibularParameters()
    ) -> "TargetMotion":
        """Resample the motion to the control period, scale it and perceive it."""
        grid = motion.resampled(period_s)
        vehicle = grid.stimulus
        target = scaling.apply(vehicle)
        return cls(grid.time_s, vehicle, target, perceive(target, period_s, vestibular))

    def __len__(self) -> int:
        return len(self.time_s)

    def reference(self, k: int, preview_steps: int) -> CueReference:
        """The reference for control step ``k``, with ``preview_steps`` future steps (views)."""
        preview = self.perceived[k + 1 : k + 1 + preview_steps] if preview_steps else None
        return CueReference(self.target[k], self.perceived[k], preview)
