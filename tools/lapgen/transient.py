"""Transient model: the car cannot jump from full braking to full throttle.

The QSS profile switches the longitudinal acceleration instantly (throttle -> brake at a
braking point, a square-root corner at an apex). Real drivers, brakes and tyres need a few
tenths of a second. The speed profile is therefore smoothed in time with a zero-phase FIR
(Hann) window of width T, and a_x is its derivative, so speed and a_x stay consistent.

A plain low-pass would raise the speed at a minimum (apex) above the grip limit. So the
profile is first eroded (moving minimum over the same width T): for every t the window of
the smoothing only averages values that are <= v_qss(t), hence

    v_out(t) = sum_k w_k * min_{|j| <= h} v_qss(t - k + j) <= v_qss(t)   (w_k >= 0, |k| <= h),

i.e. the smoothed car is never faster than the QSS car at the same place. Its amplitude
response is that of the Hann window: 0.5 at f = 1/T (2 Hz for T = 0.5 s), zero at 2/T.
The filtering runs on a uniform grid in QSS time, periodic over the lap.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, signal

FILTER_STEP = 0.005
"""Time step of the uniform grid the smoothing runs on [s]."""


def node_times(speed: np.ndarray, step: float) -> np.ndarray:
    """Time at each node of a periodic speed profile, plus the lap time as a last entry [s].

    Parameters
    ----------
    speed : numpy.ndarray
        Speed at N nodes spaced ``step`` apart [m/s], all > 0.
    step : float
        Node spacing [m].

    Returns
    -------
    numpy.ndarray
        N + 1 times [s], exact for a constant acceleration between nodes.
    """
    closed = np.append(speed, speed[0])
    return np.concatenate([[0.0], np.cumsum(2.0 * step / (closed[:-1] + closed[1:]))])


def smooth_speed(speed: np.ndarray, step: float, transition_time: float) -> np.ndarray:
    """Erode-then-Hann smoothing of a periodic speed profile in time (never faster than the input).

    Parameters
    ----------
    speed : numpy.ndarray
        QSS speed at N nodes spaced ``step`` apart in distance [m/s].
    step : float
        Node spacing [m].
    transition_time : float
        Width T of the erosion and of the Hann window [s].

    Returns
    -------
    numpy.ndarray
        Smoothed speed at the same nodes [m/s].
    """
    times = node_times(speed, step)
    period = times[-1]
    n = round(period / FILTER_STEP)
    t = np.arange(n) * (period / n)
    v = np.interp(t, times, np.append(speed, speed[0]))
    half = max(1, round(0.5 * transition_time / (period / n)))
    eroded = ndimage.minimum_filter1d(v, size=2 * half + 1, mode="wrap")
    window = signal.windows.hann(2 * half + 3)[1:-1]
    smooth = ndimage.convolve1d(eroded, window / window.sum(), mode="wrap")
    return np.interp(times[:-1], t, smooth, period=period)
