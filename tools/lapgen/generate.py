"""The whole generation: course and car files -> QSS -> transient -> 100 Hz lap motion."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tools.lapgen.course import Course, load_course
from tools.lapgen.kinematics import LapMotion, lap_motion
from tools.lapgen.qss import solve_qss
from tools.lapgen.transient import smooth_speed
from tools.lapgen.vehicle import Car, Driver, load_car

HERE = Path(__file__).resolve().parent
"""Folder of this package (holds the TOML files)."""
DEFAULT_COURSE = HERE / "course.toml"
"""Course description shipped with the tool."""
DEFAULT_CAR = HERE / "car.toml"
"""Car description shipped with the tool."""
DEFAULT_OUTPUT = HERE.parents[1] / "scenarios" / "data" / "default_lap.csv"
"""The embedded default lap of the package."""
MAX_STEP = 0.5
"""Largest spacing of the distance grid [m]."""
SAMPLE_RATE = 100.0
"""Output sample rate [Hz]."""


@dataclass(frozen=True)
class Lap:
    """Everything a generation produced."""

    course: Course
    """The closed course."""
    car: Car
    """The car."""
    driver: Driver
    """The transient parameters."""
    step: float
    """Spacing of the distance grid [m]."""
    qss_speed: np.ndarray
    """QSS speed at the grid nodes s_i = i*step [m/s]."""
    speed: np.ndarray
    """Speed after the transient model at the grid nodes [m/s]."""
    motion: LapMotion
    """The motion sampled at ``SAMPLE_RATE``."""


def generate(course_path: Path = DEFAULT_COURSE, car_path: Path = DEFAULT_CAR) -> Lap:
    """Generate the lap from a course and a car file.

    Parameters
    ----------
    course_path : pathlib.Path
        Course TOML.
    car_path : pathlib.Path
        Car TOML.

    Returns
    -------
    Lap
        The lap and its intermediate results.
    """
    course = load_course(course_path)
    car, driver = load_car(car_path)
    n = math.ceil(course.length / MAX_STEP)
    step = course.length / n
    qss_speed = solve_qss(car, course.curvature(np.arange(n) * step), step)
    speed = smooth_speed(qss_speed, step, driver.transition_time)
    return Lap(course, car, driver, step, qss_speed, speed, lap_motion(course, car, speed, step, SAMPLE_RATE))
