"""Servo tracking response of each DOF: gain and phase of a commanded sine, and the bandwidth."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platform_model.limits import DOF_NAMES
from platform_model.plant import PlatformPlant


@dataclass(frozen=True)
class SineResponse:
    """Steady-state response of one DOF to a commanded sine.

    Parameters
    ----------
    dof : str
        The DOF (one of :data:`~platform_model.limits.DOF_NAMES`).
    frequency_hz : float
        Sine frequency [Hz].
    amplitude : float
        Commanded amplitude [m or rad].
    gain : float
        Measured amplitude over commanded amplitude [-].
    phase_deg : float
        Phase lag of the measured DOF behind the command, transport delay removed [deg]
        (positive = lag).
    """

    dof: str
    frequency_hz: float
    amplitude: float
    gain: float
    phase_deg: float


def safe_amplitude(plant: PlatformPlant, dof: str, frequency_hz: float, fraction: float = 0.5) -> float:
    """Largest sine amplitude inside Table 1 at this frequency, times ``fraction``.

    Parameters
    ----------
    plant : PlatformPlant
        The plant (its limits are read).
    dof : str
        The DOF.
    frequency_hz : float
        Sine frequency [Hz].
    fraction : float
        Fraction of the limiting amplitude [-].

    Returns
    -------
    float
        Amplitude [m or rad] within the position, velocity and acceleration limits.
    """
    limit = plant.limits.dof(dof)
    w = 2.0 * math.pi * frequency_hz
    return fraction * min(limit.position, limit.velocity / w, limit.acceleration / w**2)


def sine_response(
    plant: PlatformPlant,
    dof: str,
    frequency_hz: float,
    amplitude: float | None = None,
    cycles: int = 6,
    settle_cycles: int = 2,
) -> SineResponse:
    """Command a sine on one DOF (others at neutral) and measure gain and phase.

    The sine is fitted by least squares to the last ``cycles - settle_cycles`` periods of
    the measured DOF position; the phase due to the plant's transport delay is removed.

    Parameters
    ----------
    plant : PlatformPlant
        The plant; it is reset first.
    dof : str
        The DOF to excite.
    frequency_hz : float
        Sine frequency [Hz].
    amplitude : float, optional
        Commanded amplitude [m or rad]; default :func:`safe_amplitude`.
    cycles : int
        Number of sine periods simulated.
    settle_cycles : int
        Leading periods ignored by the fit.

    Returns
    -------
    SineResponse
        Gain and phase lag beyond the transport delay.
    """
    i = DOF_NAMES.index(dof)
    if amplitude is None:
        amplitude = safe_amplitude(plant, dof, frequency_hz)
    w = 2.0 * math.pi * frequency_hz
    dt = plant.config.control_period_s
    steps = int(round(cycles / frequency_hz / dt))
    plant.reset()
    times = np.empty(steps)
    measured = np.empty(steps)
    pose = np.zeros(6)
    rate = np.zeros(6)
    for k in range(steps):
        t = (k + 1) * dt
        pose[i] = amplitude * math.sin(w * t)
        rate[i] = amplitude * w * math.cos(w * t)
        plant.command(pose, rate)
        state = plant.step()
        times[k] = state.time_s
        measured[k] = state.pose[i]
    keep = times >= settle_cycles / frequency_hz
    basis = np.column_stack([np.sin(w * times[keep]), np.cos(w * times[keep]), np.ones(keep.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, measured[keep], rcond=None)
    gain = math.hypot(a, b) / amplitude
    lag = -math.degrees(math.atan2(b, a)) - math.degrees(w * plant.config.transport_delay_s)
    return SineResponse(dof, frequency_hz, amplitude, gain, lag)


def bandwidth_hz(
    plant: PlatformPlant, dof: str, low_hz: float = 1.0, high_hz: float = 60.0, tolerance_hz: float = 0.1
) -> float:
    """Frequency where the DOF's tracking gain first falls to -3 dB (1/sqrt(2)).

    Bisection between ``low_hz`` (must pass) and ``high_hz`` (must not), using small
    amplitudes (a tenth of the Table 1 envelope) so the servos stay linear.

    Parameters
    ----------
    plant : PlatformPlant
        The plant.
    dof : str
        The DOF.
    low_hz, high_hz : float
        Bracket of the search [Hz].
    tolerance_hz : float
        Width of the final bracket [Hz].

    Returns
    -------
    float
        The -3 dB frequency [Hz] (``high_hz`` if the gain never falls that far).
    """
    threshold = 1.0 / math.sqrt(2.0)

    def passes(f: float) -> bool:
        return (
            sine_response(plant, dof, f, safe_amplitude(plant, dof, f, 0.1), cycles=8, settle_cycles=4).gain
            >= threshold
        )

    if passes(high_hz):
        return high_hz
    low, high = low_hz, high_hz
    while high - low > tolerance_hz:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if passes(mid) else (low, mid)
    return 0.5 * (low + high)
