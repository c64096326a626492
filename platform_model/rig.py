"""Names of the rig's MuJoCo elements, and where its MJCF file lives.

Code reaches MuJoCo elements through these names only (never by raw index).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from platform_model.limits import DOF_NAMES

RIG_XML: Path = Path(str(resources.files("platform_model") / "rig.xml"))
"""Path of the rig's MJCF file, the model only (without Table 1 ranges; see :mod:`platform_model.build`)."""

SCENE_XML: Path = Path(str(resources.files("platform_model") / "scene.xml"))
"""Path of the scene that includes :data:`RIG_XML` with floor, light, camera and ``<visual>``
(what :mod:`platform_model.build` compiles)."""

DOF_JOINTS: dict[str, str] = {
    "x": "surge",
    "y": "sway",
    "z": "heave",
    "roll": "roll",
    "pitch": "pitch",
    "yaw": "yaw",
}
"""MuJoCo joint that measures each DOF of :data:`~platform_model.limits.DOF_NAMES`.

``heave``, ``pitch`` and ``roll`` are the passive joints of the central tilt column; the
chain yaw -> pitch -> roll makes their joint rates equal to the Z-Y'-X'' Euler rates.
"""

JACKS: tuple[str, ...] = ("jack_front", "jack_rear_left", "jack_rear_right")
"""The three jacks of the top mechanism (prefix of their bodies, joints, sites)."""

ACTUATORS: tuple[str, ...] = (
    "surge_actuator",
    "sway_actuator",
    "yaw_actuator",
    "jack_front_actuator",
    "jack_rear_left_actuator",
    "jack_rear_right_actuator",
)
"""The six position servos, in the order of every actuator vector in cuebench."""

DIRECT_DOFS: dict[str, str] = {"surge_actuator": "x", "sway_actuator": "y", "yaw_actuator": "yaw"}
"""Actuators that drive one DOF's joint directly (their setpoint is that DOF's coordinate)."""

JACK_LEGS: dict[str, str] = {f"{jack}_actuator": f"{jack}_leg" for jack in JACKS}
"""Jack actuators and the leg (spatial tendon) each drives; setpoint = pin-to-pin length [m]."""

EYE_SITE = "eye"
"""Site at the driver's eye point; origin of the cockpit-frame sensors."""

SENSORS: dict[str, str] = {
    "specific_force": "eye_accelerometer",
    "angular_velocity": "eye_gyro",
    "orientation": "eye_orientation",
}
"""Eye-point sensors by quantity."""

MOVING_BODIES: tuple[str, ...] = (
    "surge_carriage",
    "sway_carriage",
    "turntable",
    "heave_slider",
    "tilt_cross",
    "cockpit",
    "screen",
)
"""Bodies that move, e.g. for a 3D view of the rig."""

assert tuple(DOF_JOINTS) == DOF_NAMES
