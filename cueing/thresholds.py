"""Perception thresholds of the driver: the smallest cue felt, per channel, and the tilt-rate threshold.

A property of the human, not of a cueing algorithm, so one set judges every algorithm. The
values are the ones motion-cueing studies use for the vestibular system alone (no visual
cues), in the channels of :data:`cueing.vestibular.CHANNELS`:

- specific force (otoliths), Reid & Nahon (1985), Table 3, as used for washout tuning:
  0.17 m/s^2 surge and sway, 0.28 m/s^2 heave;
- angular velocity (semicircular canals), same source: 3.0 deg/s roll, 3.6 deg/s pitch,
  2.6 deg/s yaw;
- tilt rate: 3 deg/s, the rotation-rate threshold below which tilt coordination is not
  felt as rotation (Groen & Bles, 2004). It is ONE value for roll and pitch, read from
  :data:`cueing.vestibular.TILT_RATE_THRESHOLD_DEG_S` (where the MPC's tilt-rate limit, the
  washout's and the tilt-rate metric read it too), not a second copy.

References: L. D. Reid and M. A. Nahon, "Flight simulation motion-base drive algorithms:
Part 1 - Developing and testing the equations", UTIAS Report 296, University of Toronto,
1985. E. L. Groen and W. Bles, "How to use body tilt for the simulation of linear self
motion", Journal of Vestibular Research 14(5), 375-385, 2004.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cueing.vestibular import TILT_RATE_THRESHOLD_DEG_S
from platform_model.checks import require_positive


@dataclass(frozen=True)
class PerceptionThresholds:
    """Per-channel perception thresholds (head frame, ISO 8855 axes).

    Parameters
    ----------
    specific_force : tuple of 3 float
        Threshold of the specific-force deviation from rest on x, y, z [m/s^2].
    angular_velocity : tuple of 3 float
        Threshold of the angular velocity about x, y, z (roll, pitch, yaw) [rad/s].
    tilt_rate : float
        Largest roll and pitch rate of tilt coordination that is not felt as rotation [rad/s].
    source : str
        Where the values come from.
    tilt_rate_source : str
        Where the tilt-rate threshold comes from.
    """

    specific_force: tuple[float, ...] = (0.17, 0.17, 0.28)
    angular_velocity: tuple[float, ...] = tuple(math.radians(v) for v in (3.0, 3.6, 2.6))
    tilt_rate: float = math.radians(TILT_RATE_THRESHOLD_DEG_S)
    source: str = "Reid & Nahon (1985), UTIAS Report 296"
    tilt_rate_source: str = "Groen & Bles (2004), J. Vestibular Research 14(5)"

    def __post_init__(self) -> None:
        for name in ("specific_force", "angular_velocity"):
            values = getattr(self, name)
            if len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
                raise ValueError(f"PerceptionThresholds.{name} needs 3 finite values > 0, got {values!r}")
        require_positive(self, "tilt_rate")

    @property
    def channels(self) -> np.ndarray:
        """The six thresholds in :data:`cueing.vestibular.CHANNELS` order [m/s^2, rad/s], (6,)."""
        return np.array(self.specific_force + self.angular_velocity, dtype=float)

    @property
    def tilt_rate_deg_s(self) -> float:
        """The tilt-rate threshold [deg/s]."""
        return math.degrees(self.tilt_rate)


DEFAULT_THRESHOLDS = PerceptionThresholds()
"""The thresholds cuebench judges with (see the module docstring for the sources)."""
