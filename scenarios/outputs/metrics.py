"""Run metrics (``metrics.json``): cue tracking, workspace use and violations, tilt rate, solver.

Definitions:

- per channel: RMSE and Pearson correlation of the platform-perceived against the
  target-perceived motion, and the lag of the cross-correlation peak within +-2 s
  (positive: the platform comes later). The correlation ignores amplitude (a cue rendered
  at half its size correlates as well as the full one), so beside it: the *gain*, the
  least-squares slope of the platform on the target (both about their means; 1 renders
  the full size, 0.5 half), and the *normalised error*, RMSE over the target's RMS (0 is
  perfect, 1 as far off as not moving at all). A channel whose target is *idle* (its RMS
  below :data:`IDLE_FRACTION` of the largest RMS among the channels of its kind, specific
  forces or angular velocities, or below 1e-9) has no correlation, gain, normalised error
  or lag: ``None`` in ``metrics.json``, "n/a" in tables. Where the target varies and the
  platform does not, the correlation is 0;
- per DOF, measured in the plant: the peak fraction of the Table 1 position, velocity and
  acceleration limits used; a *violation* is a measured value beyond its limit by more
  than :data:`VIOLATION_TOLERANCE` of the limit, counted as events (runs of consecutive
  steps) with their total duration; the safety envelope's interventions, likewise;
- tilt rate: the larger of the measured roll and pitch rates; its peak, and the time it
  spends above the tilt-rate threshold (the rotation perception threshold,
  :data:`cueing.vestibular.TILT_RATE_THRESHOLD_DEG_S`, a property of the driver, so the same
  for every algorithm);
- solver: solve time median, p99 and max, and the steps on fallback or hold;
- the steps in which the plant's own workspace clamp had to change a setpoint;
- false cues against the perception thresholds, and the perceived metrics under a second
  vestibular parameter set: :mod:`scenarios.outputs.false_cues`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal

from cueing.vestibular import CHANNELS, TILT_RATE_THRESHOLD_DEG_S
from platform_model.limits import DOF_NAMES, WorkspaceLimits
from scenarios.outputs.trace import read_column

VIOLATION_TOLERANCE = 0.005
"""Relative excess over a Table 1 limit that counts as a violation (servo compliance) [-]."""

MAX_LAG_S = 2.0
"""Largest lag searched in the cross-correlation [s]."""

IDLE_FRACTION = 0.01
"""A channel whose target RMS is below this fraction of the largest of its kind is idle [-]."""



@dataclass(frozen=True)
class ChannelMetrics:
    """Tracking of one perception channel (see the module docstring; ``None``: idle channel)."""

    rmse: float
    """Root-mean-square error of platform against target, perceived [m/s^2 or rad/s]."""
    correlation: float | None
    """Pearson correlation [-]."""
    lag_s: float | None
    """Lag of the cross-correlation peak, platform behind target [s]."""
    gain: float | None = None
    """Least-squares slope of the platform on the target [-]."""
    normalised_error: float | None = None
    """RMSE over the target's RMS [-]."""


@dataclass(frozen=True)
class LimitUse:
    """How one measured quantity of one DOF used its Table 1 limit."""

    peak_fraction: float
    violations: int
    violation_time_s: float


@dataclass(frozen=True)
class DofMetrics:
    """Workspace use of one DOF, measured in the plant, and the envelope's interventions."""

    position: LimitUse
    velocity: LimitUse
    acceleration: LimitUse
    envelope_interventions: int
    envelope_time_s: float


@dataclass(frozen=True)
class SolverMetrics:
    """Optimiser cost and failures."""

    median_s: float
    p99_s: float
    max_s: float
    fallback_steps: int
    hold_steps: int


@dataclass(frozen=True)
class RunMetrics:
    """Everything ``metrics.json`` holds about one run.

    ``plant_clamp_steps`` counts the steps in which the plant's own workspace clamp changed
    the setpoint it was sent (zero while the safety envelope does its job).
    """

    channels: dict[str, ChannelMetrics]
    dofs: dict[str, DofMetrics]
    peak_tilt_rate_deg_s: float
    tilt_rate_threshold_deg_s: float
    time_above_tilt_threshold_s: float
    solver: SolverMetrics
    steps: int
    duration_s: float
    total_violations: int
    plant_clamp_steps: int
    finished: bool = True
    fault: str | None = None
    notes: tuple[str, ...] = ()
    scenario: dict = field(default_factory=dict)
    false_cues: dict = field(default_factory=dict)
    """Channel -> :class:`scenarios.outputs.false_cues.ChannelFalseCues`."""
    perceived_reid_nahon: dict = field(default_factory=dict)
    """Channel -> :class:`ChannelMetrics` with both sides perceived by :data:`cueing.vestibular.REID_NAHON`."""


def _events(mask: np.ndarray, control_period_s: float) -> tuple[int, float]:
    """Number of runs of True and their total duration."""
    if not mask.any():
        return 0, 0.0
    starts = np.count_nonzero(np.diff(mask.astype(np.int8), prepend=0) == 1)
    return int(starts), float(mask.sum() * control_period_s)


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation, with the constant-signal conventions of the module docstring."""
    sa, sb = np.std(a), np.std(b)
    if sa < 1e-12 and sb < 1e-12:
        return 1.0
    if sa < 1e-12 or sb < 1e-12:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def regression_gain(target: np.ndarray, platform: np.ndarray) -> float:
    """Least-squares slope of ``platform`` on ``target``, both about their means [-] (0 for a constant target)."""
    a = target - target.mean()
    power = float(a @ a)
    return float(a @ (platform - platform.mean()) / power) if power > 0 else 0.0


def peak_lag(target: np.ndarray, platform: np.ndarray, control_period_s: float) -> float:
    """Lag of the cross-correlation peak of the platform behind the target [s]."""
    a, b = target - target.mean(), platform - platform.mean()
    if np.std(a) < 1e-12 or np.std(b) < 1e-12:
        return 0.0
    xcorr = signal.correlate(b, a, mode="full", method="fft")
    lags = signal.correlation_lags(len(b), len(a), mode="full")
    window = np.abs(lags) <= int(round(MAX_LAG_S / control_period_s))
    return float(lags[window][np.argmax(xcorr[window])] * control_period_s)


def _limit_use(values: np.ndarray, limit: float, control_period_s: float) -> LimitUse:
    magnitude = np.abs(values)
    count, duration = _events(magnitude > limit * (1.0 + VIOLATION_TOLERANCE), control_period_s)
    return LimitUse(float(magnitude.max() / limit) if len(values) else 0.0, count, duration)


def compute_metrics(
    column: Callable[[str], np.ndarray],
    limits: WorkspaceLimits,
    control_period_s: float,
    tilt_rate_threshold_deg_s: float = TILT_RATE_THRESHOLD_DEG_S,
    *,
    finished: bool = True,
    fault: str | None = None,
    notes: tuple[str, ...] = (),
    scenario: dict | None = None,
) -> RunMetrics:
    """Metrics of a run from its trace rows.

    Parameters
    ----------
    column : callable
        ``column(name)`` returns one trace column (see :mod:`scenarios.outputs.trace`) as an array;
        columns are asked for one or two at a time, so a long run's trace can be read from
        its file without holding it all in memory.
    limits : WorkspaceLimits
        Table 1.
    control_period_s : float
        Control period [s].
    tilt_rate_threshold_deg_s : float
        Rotation perception threshold for the tilt-rate metric [deg/s].
    finished : bool
        Whether the run reached its end.
    fault : str or None
        The safety envelope's latched fault.
    notes : tuple of str
        Importer repairs and warnings.
    scenario : dict, optional
        The scenario and configuration used.

    Returns
    -------
    RunMetrics
        The metrics.
    """
    col = column
    n = len(col("time_s"))
    channels = {}
    targets = {c: col(f"target_perceived_{c}") for c in CHANNELS}
    rms = {c: float(np.sqrt(np.mean(v**2))) if n else 0.0 for c, v in targets.items()}
    for c in CHANNELS:
        target, platform = targets[c], col(f"platform_perceived_{c}")
        error = float(np.sqrt(np.mean((platform - target) ** 2))) if n else 0.0
        kind = [rms[other] for other in CHANNELS if other[0] == c[0]]
        if n < 2 or rms[c] < max(IDLE_FRACTION * max(kind), 1e-9):
            channels[c] = ChannelMetrics(error, None, None)
            continue
        channels[c] = ChannelMetrics(
            rmse=error,
            correlation=correlation(target, platform),
            lag_s=peak_lag(target, platform, control_period_s),
            gain=regression_gain(target, platform),
            normalised_error=error / rms[c],
        )
    dofs, total = {}, 0
    for i, d in enumerate(DOF_NAMES):
        position = _limit_use(col(f"pos_{d}"), limits.position[i], control_period_s)
        velocity = _limit_use(col(f"vel_{d}"), limits.velocity[i], control_period_s)
        acceleration = _limit_use(col(f"acc_{d}"), limits.acceleration[i], control_period_s)
        total += position.violations + velocity.violations + acceleration.violations
        events, duration = _events(col(f"envelope_{d}") > 0, control_period_s)
        dofs[d] = DofMetrics(position, velocity, acceleration, events, duration)
    tilt = np.degrees(np.maximum(np.abs(col("vel_roll")), np.abs(col("vel_pitch"))))
    solve = col("solve_time_s")
    status = col("solver_status")
    from scenarios.outputs.false_cues import false_cue_metrics, second_model_metrics  # it builds on this module
    return RunMetrics(
        channels=channels,
        dofs=dofs,
        peak_tilt_rate_deg_s=float(tilt.max()) if n else 0.0,
        tilt_rate_threshold_deg_s=tilt_rate_threshold_deg_s,
        time_above_tilt_threshold_s=float(np.count_nonzero(tilt > tilt_rate_threshold_deg_s) * control_period_s),
        solver=SolverMetrics(
            median_s=float(np.median(solve)) if n else 0.0,
            p99_s=float(np.percentile(solve, 99)) if n else 0.0,
            max_s=float(solve.max()) if n else 0.0,
            fallback_steps=int(np.count_nonzero(status == 1)),
            hold_steps=int(np.count_nonzero(status == 2)),
        ),
        steps=n,
        duration_s=n * control_period_s,
        total_violations=total,
        plant_clamp_steps=int(np.count_nonzero(col("plant_clamped"))),
        finished=finished,
        fault=fault,
        notes=tuple(notes),
        scenario=scenario or {},
        false_cues=false_cue_metrics(col, control_period_s),
        perceived_reid_nahon=second_model_metrics(col, control_period_s),
    )


def metrics_from_trace(path: str | Path, limits: WorkspaceLimits, control_period_s: float, **kwargs) -> RunMetrics:
    """:func:`compute_metrics` on a ``trace.parquet`` file, read column by column."""
    return compute_metrics(lambda name: read_column(path, name), limits, control_period_s, **kwargs)


def is_finite(metrics: RunMetrics) -> bool:
    """Whether every number in the metrics is finite."""
    numbers = [metrics.peak_tilt_rate_deg_s, metrics.time_above_tilt_threshold_s]
    for ch in metrics.channels.values():
        numbers += [v for v in (ch.rmse, ch.correlation, ch.lag_s, ch.gain, ch.normalised_error) if v is not None]
    for dof in metrics.dofs.values():
        numbers += [dof.position.peak_fraction, dof.velocity.peak_fraction, dof.acceleration.peak_fraction]
    numbers += [metrics.solver.median_s, metrics.solver.p99_s, metrics.solver.max_s]
    return all(math.isfinite(v) for v in numbers)


def scaling_text(metrics: RunMetrics) -> str:
    """One line on the vehicle-to-target scaling the run used (from its scenario summary)."""
    scaling = metrics.scenario.get("scaling", {})
    gain = ", ".join(f"{g:g}" for g in scaling.get("gain", ()))
    limit = scaling.get("limit")
    limit_text = "none" if limit is None else ", ".join(f"{v:g}" for v in limit) + " m/s^2 or rad/s"
    return f"scaling of f_x, f_y, f_z, w_x, w_y, w_z: gain ({gain}), limit ({limit_text})"


def metrics_from_dict(data: dict) -> RunMetrics:
    """The :class:`RunMetrics` of a ``metrics.json`` (as written by the runner)."""
    dofs = {
        name: DofMetrics(*(LimitUse(**d[q]) for q in ("position", "velocity", "acceleration")),
                         d["envelope_interventions"], d["envelope_time_s"])
        for name, d in data["dofs"].items()
    }
    from scenarios.outputs.false_cues import false_cues_from_dict  # it builds on this module

    typed = {"channels", "dofs", "solver", "notes", "false_cues", "perceived_reid_nahon"}
    fields = {f.name for f in dataclasses.fields(RunMetrics)} - typed
    return RunMetrics(
        channels={name: ChannelMetrics(**c) for name, c in data["channels"].items()},
        dofs=dofs,
        solver=SolverMetrics(**data["solver"]),
        notes=tuple(data.get("notes", ())),
        false_cues=false_cues_from_dict(data.get("false_cues", {})),
        perceived_reid_nahon={name: ChannelMetrics(**c) for name, c in data.get("perceived_reid_nahon", {}).items()},
        **{k: v for k, v in data.items() if k in fields},
    )
