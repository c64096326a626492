"""Quasi-steady-state (QSS) minimum-time speed profile of a point-mass car on a closed course.

Three passes over a uniform grid in distance s (three concatenated laps, middle one kept,
which makes the profile periodic):

1. lateral limit: v_lat(s) from m*v^2*|kappa| = mu(N)*N (``Car.cornering_speed``);
2. forward pass (accelerating): the lateral demand uses part of the friction ellipse, the
   rest limits the driven axle, and the engine limits the power:
   F_x = min(sqrt(1 - (F_y/F_grip)^2) * F_traction, eta*P/v),
   d(v^2)/ds = 2*(F_x - F_resist)/m;
3. backward pass (braking, integrated from the end): all four tyres brake,
   -d(v^2)/ds = 2*(sqrt(1 - (F_y/F_grip)^2) * F_grip + F_resist)/m.

The profile is the pointwise minimum of the three. Each pass clamps to v_lat.
"""

from __future__ import annotations

import math

import numpy as np

from tools.lapgen.vehicle import Car

PERIODIC_TOLERANCE = 1e-9
"""Largest start/end speed mismatch of the middle lap accepted as periodic [m/s]."""


def _ellipse_rest(car: Car, v: float, kappa: float) -> float:
    """Share of the longitudinal friction semi-axis left by the lateral demand at ``v`` [m/s] [-]."""
    usage = car.mass * v * v * abs(kappa) / car.grip_force(v)
    return math.sqrt(1.0 - usage * usage) if usage < 1.0 else 0.0


def _forward(car: Car, kappa: list[float], v_lat: list[float], step: float, v_start: float) -> list[float]:
    """Accelerating pass from ``v_start`` [m/s] over the grid [m/s]."""
    v = min(v_start, v_lat[0])
    out = [v]
    for k, v_next_max in zip(kappa[:-1], v_lat[1:], strict=True):
        drive = min(_ellipse_rest(car, v, k) * car.traction_force(v), car.engine_force(v))
        u = v * v + 2.0 * step * (drive - car.resistance(v)) / car.mass
        v = min(math.sqrt(max(u, 0.0)), v_next_max)
        out.append(v)
    return out


def _backward(car: Car, kappa: list[float], v_lat: list[float], step: float, v_end: float) -> list[float]:
    """Braking pass from the end of the grid, integrated backwards from ``v_end`` [m/s] [m/s]."""
    v = min(v_end, v_lat[-1])
    out = [v]
    for k, v_prev_max in zip(kappa[:0:-1], v_lat[-2::-1], strict=True):
        brake = _ellipse_rest(car, v, k) * car.grip_force(v)
        u = v * v + 2.0 * step * (brake + car.resistance(v)) / car.mass
        v = min(math.sqrt(u), v_prev_max)
        out.append(v)
    return out[::-1]


def solve_qss(car: Car, kappa: np.ndarray, step: float) -> np.ndarray:
    """Periodic QSS minimum-time speed profile.

    Parameters
    ----------
    car : Car
        The car.
    kappa : numpy.ndarray
        Curvature at the N grid nodes s_i = i*step of one lap [1/m] (node N would be node 0).
    step : float
        Grid spacing [m].

    Returns
    -------
    numpy.ndarray
        Speed at the N nodes [m/s].

    Raises
    ------
    RuntimeError
        If the middle of three laps is not periodic (no corner binds the speed).
    """
    n = len(kappa)
    v_lat = car.cornering_speed(kappa)
    kappa3, v_lat3 = np.tile(kappa, 3).tolist(), np.tile(v_lat, 3).tolist()
    v_start = float(v_lat.min())
    speed = np.minimum(_forward(car, kappa3, v_lat3, step, v_start), _backward(car, kappa3, v_lat3, step, v_start))
    if abs(speed[2 * n] - speed[n]) > PERIODIC_TOLERANCE:
        raise RuntimeError("the QSS profile did not become periodic within one lap")
    return speed[n : 2 * n]
