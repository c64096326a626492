"""Settings of the offline optimum (typed, frozen, checked; loadable from TOML)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cueing.mpc.config import MpcConfig
from platform_model.checks import require_non_negative, require_positive


@dataclass(frozen=True)
class OptimalConfig:
    """Settings of :class:`cueing.optimal.algorithm.OptimalCueing`.

    Parameters
    ----------
    mpc : MpcConfig
        The MPC whose problem is solved: its perception model (vestibular parameters,
        control period), weights, limit margin, tilt-rate limit and platform delay. Its
        ``prediction_horizon`` only normalises the weights (see :mod:`cueing.optimal.problem`);
        the horizons, moves, preview and solver settings of the MPC play no part.
    window_s : float or None
        Length of one QP [s]; None solves the whole run in one QP (the default).
    overlap_s : float
        With windows: how much of each window is discarded and re-planned by the next [s]
        (each window keeps ``window_s - overlap_s`` of its plan).
    max_duration_s : float
        Longest run the optimum accepts in one QP [s]: the preview it asks the loop for.
    eps_abs, eps_rel : float
        PIQP's absolute and relative tolerances [-].
    max_iter : int
        PIQP's iteration limit [-].
    """

    mpc: MpcConfig = field(default_factory=MpcConfig)
    window_s: float | None = None
    overlap_s: float = 10.0
    max_duration_s: float = 3600.0
    eps_abs: float = 1e-7
    eps_rel: float = 1e-8
    max_iter: int = 200

    def __post_init__(self) -> None:
        if self.window_s is not None and not (math.isfinite(self.window_s) and self.window_s > 0):
            raise ValueError("OptimalConfig.window_s must be > 0 or None")
        require_non_negative(self, "overlap_s")
        if self.window_s is not None and not self.overlap_s < self.window_s:
            raise ValueError("OptimalConfig.overlap_s must be shorter than window_s")
        require_positive(self, "max_duration_s")
        if not (self.eps_abs > 0 and self.eps_rel >= 0 and self.max_iter >= 1):
            raise ValueError("OptimalConfig needs eps_abs > 0, eps_rel >= 0, max_iter >= 1")

    @property
    def control_period_s(self) -> float:
        """Control period [s]."""
        return self.mpc.control_period_s

    @property
    def window_steps(self) -> int | None:
        """Steps per QP, or None for the whole run."""
        return None if self.window_s is None else max(2, int(round(self.window_s / self.control_period_s)))

    @property
    def keep_steps(self) -> int | None:
        """Steps of each window's plan that are played (the rest is re-planned), or None."""
        if self.window_s is None:
            return None
        return max(1, int(round((self.window_s - self.overlap_s) / self.control_period_s)))
