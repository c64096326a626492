"""What a tuning trial is scored on: cue error and false cues (minimised), hard constraints.

Per lap (one closed-loop run in the MuJoCo plant):

- **cue error**: the run metrics' normalised error of f_x, f_y and w_z (the RMS of the
  perceived error, platform against target, over the RMS of the perceived target: 1 = as
  bad as no motion at all), averaged with :attr:`ObjectiveConfig.channel_weights` over the
  channels that are not idle in the lap (a channel with nothing to feel, such as f_y in
  straight braking, has no normalised error and is left out);
- **false cues** [s]: the time the platform's tilt rate is above the rotation threshold
  (the run metrics' ``time_above_tilt_threshold_s``), plus the time at which a perceived
  platform cue of one of the three channels is above its threshold with the sign opposite
  to the target's;
- **constraints** (counts; feasible when all are 0): workspace violations measured in the
  plant, envelope interventions, steps on HOLD, and an unfinished run (a latched fault).

A trial's objectives are the mean and the worst lap's cue error and the false-cue time
summed over the laps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenarios.outputs.metrics import RunMetrics
from scenarios.outputs.trace import read_column

CHANNELS = ("f_x", "f_y", "w_z")
"""The perceived channels the cue error is measured on."""

OBJECTIVES = ("cue_error_mean", "cue_error_worst", "false_cue_s")
"""Names of the trial's objectives, in Optuna's order (all minimised)."""

CONSTRAINTS = ("violations", "interventions", "hold_steps", "unfinished")
"""Names of the hard constraints (each must be 0)."""


@dataclass(frozen=True)
class ObjectiveConfig:
    """Weights and thresholds of the objectives (the ``[objectives]`` table of a space file).

    The thresholds are those of Reid & Nahon (UTIAS Report 296, 1985); TO BE REPOINTED to
    ``cueing/thresholds.py`` (issue 15) when it is on main.

    Parameters
    ----------
    channel_weights : tuple of 3 float
        Weights of the normalised f_x, f_y and w_z errors in the cue error [-].
    force_threshold_m_s2 : float
        Perception threshold of a horizontal specific force cue [m/s^2].
    yaw_rate_threshold_deg_s : float
        Perception threshold of a yaw-rate cue [deg/s].
    """

    channel_weights: tuple[float, ...] = (1.0, 1.0, 1.0)
    force_threshold_m_s2: float = 0.17
    yaw_rate_threshold_deg_s: float = 2.6

    def __post_init__(self) -> None:
        if (
            len(self.channel_weights) != len(CHANNELS)
            or not all(w >= 0 for w in self.channel_weights)
            or not any(self.channel_weights)
        ):
            raise ValueError(
                f"channel_weights needs {len(CHANNELS)} weights >= 0, not all 0, got {self.channel_weights!r}"
            )
        if not (self.force_threshold_m_s2 > 0 and self.yaw_rate_threshold_deg_s > 0):
            raise ValueError("the perception thresholds must be > 0")

    @property
    def thresholds(self) -> np.ndarray:
        """Thresholds of f_x, f_y [m/s^2] and w_z [rad/s]."""
        return np.array(
            [self.force_threshold_m_s2, self.force_threshold_m_s2, math.radians(self.yaw_rate_threshold_deg_s)]
        )


@dataclass(frozen=True)
class LapScore:
    """The score of one lap.

    Parameters
    ----------
    cue_error : float
        Weighted normalised perceived error [-].
    channel_errors : dict of str to float
        The normalised error of each channel that counts (see the module docstring) [-].
    tilt_over_s : float
        Time the tilt rate was above the rotation threshold [s].
    wrong_sign_s : float
        Time a perceived platform cue above threshold had the target's opposite sign [s].
    violations, interventions, hold_steps : int
        Plant violation events, envelope intervention events, steps on HOLD.
    finished : bool
        Whether the run reached its end without a fault.
    duration_s : float
        Simulated time [s].
    """

    cue_error: float
    channel_errors: dict[str, float]
    tilt_over_s: float
    wrong_sign_s: float
    violations: int
    interventions: int
    hold_steps: int
    finished: bool
    duration_s: float

    @property
    def false_cue_s(self) -> float:
        """Tilt-rate and wrong-sign time together [s]."""
        return self.tilt_over_s + self.wrong_sign_s


def score_lap(trace: str | Path, metrics: RunMetrics, config: ObjectiveConfig, period_s: float) -> LapScore:
    """Score one run from its trace (six columns read) and its metrics."""
    errors, wrong, weight, weighted = {}, None, 0.0, 0.0
    for c, threshold, w in zip(CHANNELS, config.thresholds, config.channel_weights):
        target, platform = read_column(trace, f"target_perceived_{c}"), read_column(trace, f"platform_perceived_{c}")
        opposite = (np.abs(platform) > threshold) & (platform * target < 0)
        wrong = opposite if wrong is None else wrong | opposite
        error = metrics.channels[c].normalised_error
        if error is not None:
            errors[c] = error
            weight, weighted = weight + w, weighted + w * error
    cue = weighted / weight if weight > 0 else 0.0
    return LapScore(
        cue_error=cue,
        channel_errors=errors,
        tilt_over_s=metrics.time_above_tilt_threshold_s,
        wrong_sign_s=float(np.count_nonzero(wrong) * period_s),
        violations=metrics.total_violations,
        interventions=sum(d.envelope_interventions for d in metrics.dofs.values()),
        hold_steps=metrics.solver.hold_steps,
        finished=metrics.finished and metrics.fault is None,
        duration_s=metrics.duration_s,
    )


@dataclass(frozen=True)
class TrialOutcome:
    """A trial's laps and what Optuna is told.

    Parameters
    ----------
    laps : dict of str to LapScore
        The score of each training scenario, by name.
    wall_time_s : float
        Wall time of the trial in its worker [s].
    peak_rss_mb : float
        Peak resident memory of the worker process so far [MiB].
    worker : str
        Where it ran (host and process id).
    """

    laps: dict[str, LapScore]
    wall_time_s: float
    peak_rss_mb: float
    worker: str

    @property
    def values(self) -> tuple[float, float, float]:
        """The objectives (:data:`OBJECTIVES`)."""
        cue = [lap.cue_error for lap in self.laps.values()]
        return float(np.mean(cue)), float(np.max(cue)), float(sum(lap.false_cue_s for lap in self.laps.values()))

    @property
    def constraints(self) -> tuple[float, float, float, float]:
        """The constraint counts (:data:`CONSTRAINTS`); feasible when all are 0."""
        laps = self.laps.values()
        return (
            float(sum(lap.violations for lap in laps)),
            float(sum(lap.interventions for lap in laps)),
            float(sum(lap.hold_steps for lap in laps)),
            float(sum(not lap.finished for lap in laps)),
        )

    @property
    def reason(self) -> str:
        """Why the trial is infeasible, lap by lap ('' when it is feasible)."""
        parts = []
        for name, lap in self.laps.items():
            what = [
                f"{n} {v}" for n, v in zip(CONSTRAINTS[:3], (lap.violations, lap.interventions, lap.hold_steps)) if v
            ]
            if not lap.finished:
                what.append("fault")
            if what:
                parts.append(f"{name}: {', '.join(what)}")
        return "; ".join(parts)
