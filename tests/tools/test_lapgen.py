"""Tests of the default-lap generator ``tools.lapgen`` and of the lap it ships."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.spatial import cKDTree

from tools.lapgen.__main__ import main
from tools.lapgen.course import Corner, Straight, close_course, load_course
from tools.lapgen.export import COLUMNS, csv_text
from tools.lapgen.generate import DEFAULT_CAR, DEFAULT_COURSE, DEFAULT_OUTPUT, SAMPLE_RATE, generate
from tools.lapgen.vehicle import Car, load_car

G = 9.81


@pytest.fixture(scope="module")
def lap():
    return generate()


@pytest.fixture(scope="module")
def course():
    return load_course(DEFAULT_COURSE)


@pytest.fixture(scope="module")
def car() -> Car:
    return load_car(DEFAULT_CAR)[0]


@pytest.fixture(scope="module")
def shipped() -> dict[str, np.ndarray]:
    """The shipped CSV, one array per column."""
    table = np.loadtxt(DEFAULT_OUTPUT, delimiter=",", skiprows=1)
    return dict(zip(COLUMNS, table.T, strict=True))


def road_frame(d: dict[str, np.ndarray]) -> np.ndarray:
    """Body-frame acceleration of the CSV rotated back into the yaw-aligned road frame (R_y R_x a)."""
    cr, sr, cp, sp = np.cos(d["roll"]), np.sin(d["roll"]), np.cos(d["pitch"]), np.sin(d["pitch"])
    x, y, z = d["a_x"], d["a_y"], d["a_z"]
    y1, z1 = cr * y - sr * z, sr * y + cr * z
    return np.stack([cp * x + sp * z1, y1, -sp * x + cp * z1], axis=1)


# --- reproducibility and format -------------------------------------------------------


def test_regeneration_is_byte_identical(lap):
    assert DEFAULT_OUTPUT.read_bytes() == csv_text(lap.motion).encode("ascii")


def test_check_flag(tmp_path: Path, capsys):
    assert main(["--check"]) == 0
    out = tmp_path / "lap.csv"
    assert main(["--check", "--out", str(out)]) == 1  # missing
    assert main(["--out", str(out)]) == 0
    assert out.read_bytes() == DEFAULT_OUTPUT.read_bytes()
    out.write_bytes(out.read_bytes().replace(b"0.010000,", b"0.010001,", 1))
    assert main(["--check", "--out", str(out)]) == 1
    capsys.readouterr()


def test_csv_format(shipped):
    text = DEFAULT_OUTPUT.read_text(encoding="ascii")
    lines = text.split("\n")
    assert lines[0] == "time_s,a_x,a_y,a_z,w_x,w_y,w_z,roll,pitch,speed_mps,distance_m"
    assert text.endswith("\n") and "\r" not in text
    assert all(len(line.split(",")) == 11 for line in lines[1:-1])
    assert all(len(value.split(".")[1]) == 6 for value in lines[1].split(","))
    t = shipped["time_s"]
    assert t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), 1.0 / SAMPLE_RATE, atol=1e-9)


# --- course ---------------------------------------------------------------------------


def test_course_closes_and_has_the_right_size(course):
    assert 4500.0 <= course.length <= 5500.0
    assert course.knot_heading[-1] == pytest.approx(2.0 * math.pi, abs=1e-12)
    assert np.linalg.norm(course.position(np.array(course.length)) - course.position(np.array(0.0))) < 0.5
    # independent check: integrate the curvature twice with the trapezoidal rule
    s = np.linspace(0.0, course.length, 200_001)
    heading = cumulative_trapezoid(course.curvature(s), s, initial=0.0)
    assert heading[-1] == pytest.approx(2.0 * math.pi, abs=1e-6)
    end = [np.trapezoid(np.cos(heading), s), np.trapezoid(np.sin(heading), s)]
    assert np.hypot(*end) < 0.5
    np.testing.assert_allclose(course.heading(s[:-1]), heading[:-1], atol=1e-6)


def test_course_character(course):
    corners = [seg for seg in course.segments if isinstance(seg, Corner)]
    assert 15 <= len(corners) <= 20
    radii = [seg.radius for seg in corners]
    assert min(radii) < 20.0 and max(radii) > 200.0  # a hairpin and fast sweepers
    assert all(isinstance(seg, Straight) and seg.length > 0 for seg in course.segments if not isinstance(seg, Corner))
    kappa = course.curvature(np.arange(0.0, course.length, 0.1))
    assert np.abs(np.diff(kappa)).max() < 0.1 * 1.0 / 15.0  # continuous (clothoids, no jumps)


def test_course_does_not_cross_itself(course):
    s = np.arange(0.0, course.length, 2.0)
    xy = course.position(s)
    pairs = np.array(sorted(cKDTree(xy).query_pairs(25.0)))
    along = np.abs(s[pairs[:, 0]] - s[pairs[:, 1]])
    assert np.minimum(along, course.length - along).max() < 40.0


# --- physics of the shipped lap -------------------------------------------------------


def test_peaks_and_lap_time(shipped):
    a_x, a_y, v, t = shipped["a_x"], shipped["a_y"], shipped["speed_mps"], shipped["time_s"]
    assert 1.0 <= np.abs(a_y).max() / G <= 1.6
    assert 1.0 <= -a_x.min() / G <= 1.6
    assert 0.3 <= a_x.max() / G <= 0.8
    assert 120.0 <= t[-1] <= 140.0
    assert v.min() > 10.0
    assert np.abs(np.diff(v)).max() <= 1.05 * np.abs(a_x).max() / SAMPLE_RATE


def test_friction_ellipse_and_power(shipped, car):
    a = road_frame(shipped)
    v = shipped["speed_mps"]
    fx = car.mass * a[:, 0] + car.resistance(v)  # tyre force
    fy = car.mass * a[:, 1]
    fx_limit = np.where(fx >= 0.0, car.traction_force(v), car.grip_force(v))
    usage = np.hypot(fx / fx_limit, fy / car.grip_force(v))
    assert usage.max() <= 1.01
    assert usage.max() >= 0.99  # the lap is at the limit somewhere
    assert (fx * v).max() <= 1.01 * car.drivetrain_efficiency * car.power


def test_rates_and_lateral_are_consistent(shipped, course):
    v, w_z = shipped["speed_mps"], shipped["w_z"]
    kappa = course.curvature(shipped["distance_m"])
    np.testing.assert_allclose(w_z, v * kappa, atol=2e-3)
    np.testing.assert_allclose(shipped["a_y"], v * w_z, atol=0.1)  # before the attitude rotation
    np.testing.assert_allclose(road_frame(shipped)[:, 1], v * v * kappa, atol=2e-3)
    np.testing.assert_allclose(road_frame(shipped)[:, 2], 0.0, atol=1e-5)
    # body rates -> Z-Y'-X'' Euler rates; they integrate to the attitude and give psi' = v*kappa
    p, q, r = shipped["w_x"], shipped["w_y"], w_z
    roll, pitch, t = shipped["roll"], shipped["pitch"], shipped["time_s"]
    yaw_rate = (q * np.sin(roll) + r * np.cos(roll)) / np.cos(pitch)
    roll_rate = p + yaw_rate * np.sin(pitch)
    pitch_rate = q * np.cos(roll) - r * np.sin(roll)
    np.testing.assert_allclose(yaw_rate, v * kappa, atol=1e-5)
    # (the roll rate steps where a clothoid starts or ends: up to ~2.5e-4 rad trapezoid error per step)
    np.testing.assert_allclose(cumulative_trapezoid(roll_rate, t, initial=0.0), roll - roll[0], atol=1e-3)
    np.testing.assert_allclose(cumulative_trapezoid(pitch_rate, t, initial=0.0), pitch - pitch[0], atol=2e-4)


def test_speed_is_the_integral_of_ax(shipped):
    a_x = road_frame(shipped)[:, 0]
    v, t = shipped["speed_mps"], shipped["time_s"]
    np.testing.assert_allclose(cumulative_trapezoid(a_x, t, initial=0.0), v - v[0], atol=0.02)
    np.testing.assert_allclose(cumulative_trapezoid(v, t, initial=0.0), shipped["distance_m"], atol=0.05)


def test_lap_is_periodic(shipped, lap):
    v, a_x = shipped["speed_mps"], shipped["a_x"]
    assert abs(v[-1] - v[0]) < 0.05
    assert abs(a_x[-1] - a_x[0]) < 0.05
    assert lap.course.length - shipped["distance_m"][-1] < v[0] / SAMPLE_RATE


def test_transient_is_smooth_and_never_faster_than_qss(lap, shipped):
    assert np.all(lap.speed <= lap.qss_speed + 1e-3)
    jerk = np.diff(shipped["a_x"]) * SAMPLE_RATE
    assert np.abs(jerk).max() < 100.0  # [m/s^3]; the QSS switches brake <-> throttle in one step
    qss_ax = np.diff(lap.qss_speed**2) / (2.0 * lap.step)
    assert np.abs(np.diff(qss_ax)).max() > 5.0


def test_sign_conventions(shipped, course):
    kappa = course.curvature(shipped["distance_m"])
    left, right = kappa > 1.0 / 150.0, kappa < -1.0 / 150.0
    assert left.sum() > 100 and right.sum() > 100
    for name in ("a_y", "w_z", "roll"):
        assert np.all(shipped[name][left] > 0.0), name
        assert np.all(shipped[name][right] < 0.0), name
    braking, accelerating = shipped["a_x"] < -3.0, shipped["a_x"] > 3.0
    assert braking.sum() > 100 and accelerating.sum() > 100
    assert np.all(shipped["pitch"][braking] > 0.0)
    assert np.all(shipped["pitch"][accelerating] < 0.0)


def test_attitude_gradients(shipped):
    a = road_frame(shipped)
    np.testing.assert_allclose(shipped["roll"], math.radians(1.5) / G * a[:, 1], atol=1e-6)
    np.testing.assert_allclose(shipped["pitch"], -math.radians(1.0) / G * a[:, 0], atol=1e-6)


# --- validation -----------------------------------------------------------------------


def test_invalid_parameters_raise():
    with pytest.raises(ValueError, match="radius"):
        Corner("left", -10.0, 1.0, 10.0, 10.0)
    with pytest.raises(ValueError, match="angle"):
        Corner("left", 10.0, 0.5, 10.0, 10.0)  # the clothoids alone turn 1 rad
    with pytest.raises(ValueError, match="direction"):
        Corner("up", 10.0, 1.0, 5.0, 5.0)
    with pytest.raises(ValueError, match="length"):
        Straight(0.0)
    car = load_car(DEFAULT_CAR)[0]
    with pytest.raises(ValueError, match="mass"):
        replace(car, mass=-1.0)
    with pytest.raises(ValueError, match="fraction"):
        replace(car, rear_weight_fraction=1.5)


def test_closure_needs_usable_unknowns():
    quarter = Corner("left", 50.0, math.pi / 2, 20.0, 20.0)
    with pytest.raises(ValueError, match="exactly"):
        close_course("x", (Straight(None), quarter, quarter, quarter, Corner("left", 50.0, None, 20.0, 20.0)))
    with pytest.raises(ValueError, match="parallel"):
        close_course(
            "x",
            (
                Straight(None),
                quarter,
                Straight(100.0),
                quarter,
                Straight(None),
                quarter,
                Corner("left", 50.0, None, 20.0, 20.0),
            ),
        )
    square = close_course(
        "x", (Straight(None), quarter, Straight(None), quarter, Straight(200.0), quarter, Straight(200.0),
              Corner("left", 50.0, None, 20.0, 20.0))
    )
    np.testing.assert_allclose([seg.length for seg in square.segments[::2]], 200.0)
    assert np.linalg.norm(square.position(np.array(square.length))) < 1e-9


def test_unknown_toml_key_raises(tmp_path: Path):
    path = tmp_path / "course.toml"
    path.write_text('[[segment]]\ntype = "straight"\nlenght = 100.0\n')
    with pytest.raises(ValueError, match="unknown keys"):
        load_course(path)
