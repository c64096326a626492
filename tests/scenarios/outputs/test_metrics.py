"""The gain-aware tracking metrics, idle channels, and metrics.json read back."""

import json
from dataclasses import asdict

import numpy as np

from cueing.vestibular import CHANNELS
from platform_model.limits import TABLE_1
from scenarios.outputs.metrics import compute_metrics, metrics_from_dict
from scenarios.outputs.trace import COLUMNS

N = 2000


def trace(target: dict, platform: dict):
    """A column getter: the given perceived channels, zeros elsewhere (a platform at rest)."""
    columns = {column.name: np.zeros(N) for column in COLUMNS}
    columns["time_s"] = np.arange(N) * 0.01
    for c in CHANNELS:
        columns[f"target_perceived_{c}"] = target.get(c, np.zeros(N))
        columns[f"platform_perceived_{c}"] = platform.get(c, np.zeros(N))
    return lambda name: columns[name]


def test_gain_sees_the_amplitude_that_correlation_ignores():
    wave = np.sin(np.arange(N) * 0.01 * 2 * np.pi * 0.2)
    half = compute_metrics(trace({"f_x": wave}, {"f_x": 0.5 * wave}), TABLE_1, 0.01).channels["f_x"]
    full = compute_metrics(trace({"f_x": wave}, {"f_x": wave}), TABLE_1, 0.01).channels["f_x"]
    assert half.correlation == full.correlation == 1.0
    assert abs(half.gain - 0.5) < 1e-12 and abs(full.gain - 1.0) < 1e-12
    assert abs(half.normalised_error - 0.5) < 1e-12 and full.normalised_error < 1e-12


def test_idle_channels_report_none_not_a_perfect_or_zero_score():
    wave = np.sin(np.arange(N) * 0.01)
    metrics = compute_metrics(trace({"f_x": wave, "f_y": 0.005 * wave, "w_z": 0.1 * wave}, {"f_y": 0.1 * wave}),
                              TABLE_1, 0.01)
    for c in ("f_y", "f_z", "w_x", "w_y"):  # below 1 % of f_x, zero; zero against w_z
        ch = metrics.channels[c]
        assert (ch.correlation, ch.gain, ch.normalised_error, ch.lag_s) == (None, None, None, None), c
    assert metrics.channels["f_y"].rmse > 0  # the platform still moved: the error is reported
    assert metrics.channels["w_z"].correlation == 0.0  # asked and not given: a real zero
    assert metrics_from_dict(json.loads(json.dumps(asdict(metrics)))) == metrics
