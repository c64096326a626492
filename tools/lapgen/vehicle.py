"""Car and driver parameters and the force limits of the point-mass car model.

The force functions take the speed as a float or a numpy array (``engine_force``: a float)
and use plain arithmetic, so the QSS passes can call them per step without numpy overhead.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Car:
    """Point-mass sports car with aero, a friction ellipse and quasi-static attitude."""

    mass: float
    """Mass incl. driver [kg]."""
    power: float
    """Peak engine power [W], taken as available at every speed (ideal gearbox)."""
    drivetrain_efficiency: float
    """Engine-to-wheel power efficiency [-], in (0, 1]."""
    rear_weight_fraction: float
    """Static share of the weight on the driven (rear) axle [-], in (0, 1]."""
    friction: float
    """Tyre-road friction coefficient at static load [-]."""
    load_sensitivity: float
    """Friction drop per unit relative load increase [-]: mu = friction*(1 - k*(N/N_static - 1))."""
    lift_area: float
    """Downforce coefficient times frontal area, C_L*A [m^2]."""
    downforce_rear_share: float
    """Share of the downforce on the rear axle [-], in [0, 1]."""
    drag_area: float
    """Drag coefficient times frontal area, C_D*A [m^2]."""
    rolling_resistance: float
    """Rolling-resistance coefficient on the static weight [-]."""
    roll_gradient: float
    """Body roll per lateral acceleration [rad/(m/s^2)] (positive roll for a left turn)."""
    pitch_gradient: float
    """Body pitch (nose down) per deceleration [rad/(m/s^2)]."""
    air_density: float
    """Ambient air density [kg/m^3]."""
    gravity: float
    """Gravitational acceleration [m/s^2]."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"Car.{f.name} must be finite and >= 0, got {value!r}")
        for name in ("mass", "power", "friction", "drag_area", "air_density", "gravity"):
            if getattr(self, name) == 0:
                raise ValueError(f"Car.{name} must be > 0")
        for name in ("drivetrain_efficiency", "rear_weight_fraction", "downforce_rear_share"):
            if getattr(self, name) > 1:
                raise ValueError(f"Car.{name} is a fraction and must be <= 1, got {getattr(self, name)!r}")
        if self.drivetrain_efficiency == 0 or self.rear_weight_fraction == 0:
            raise ValueError("Car.drivetrain_efficiency and Car.rear_weight_fraction must be > 0")
        if self.load_sensitivity >= 1:
            raise ValueError(
                "Car.load_sensitivity must be < 1 (friction > 0 at twice the static load), got "
                f"{self.load_sensitivity!r}"
            )

    @property
    def weight(self) -> float:
        """Static weight m*g [N]."""
        return self.mass * self.gravity

    def downforce(self, v):
        """Aerodynamic downforce at speed ``v`` [m/s] [N]."""
        return 0.5 * self.air_density * self.lift_area * v * v

    def resistance(self, v):
        """Aerodynamic drag plus rolling resistance at speed ``v`` [m/s] [N]."""
        return 0.5 * self.air_density * self.drag_area * v * v + self.rolling_resistance * self.weight

    def _grip(self, load, static_load):
        """Friction force limit mu(N)*N of tyres carrying ``load`` whose static load is ``static_load`` [N]."""
        return self.friction * (1.0 - self.load_sensitivity * (load / static_load - 1.0)) * load

    def grip_force(self, v):
        """Friction-circle radius of all four tyres at speed ``v`` [m/s] [N] (lateral and braking limit)."""
        return self._grip(self.weight + self.downforce(v), self.weight)

    def traction_force(self, v):
        """Longitudinal grip of the driven (rear) axle at speed ``v`` [m/s] [N] (driving limit)."""
        static = self.rear_weight_fraction * self.weight
        return self._grip(static + self.downforce_rear_share * self.downforce(v), static)

    def engine_force(self, v):
        """Tractive force the engine can deliver at speed ``v`` (a float) [m/s] [N] (infinite at rest)."""
        return self.drivetrain_efficiency * self.power / v if v > 0 else math.inf

    def cornering_speed(self, kappa: np.ndarray) -> np.ndarray:
        """Highest speed with pure cornering, m*v^2*|kappa| = grip_force(v) [m/s].

        With N = m*g + c*v^2 the condition is a quadratic in u = v^2,
        A*u^2 + B*u - C = 0 with A = mu*k*c^2/(m*g), B = m*|kappa| - mu*(1-k)*c, C = mu*m*g,
        whose positive root is u = 2*C / (B + sqrt(B^2 + 4*A*C)); infinite if it has none.

        Parameters
        ----------
        kappa : numpy.ndarray
            Path curvature [1/m].

        Returns
        -------
        numpy.ndarray
            Limit speed [m/s]; ``inf`` where grip grows faster than the demand (straights).
        """
        c = 0.5 * self.air_density * self.lift_area
        mu, k = self.friction, self.load_sensitivity
        a = mu * k * c * c / self.weight
        b = self.mass * np.abs(kappa) - mu * (1.0 - k) * c
        cc = mu * self.weight
        denominator = b + np.sqrt(b * b + 4.0 * a * cc)
        with np.errstate(divide="ignore"):
            return np.where(denominator > 0, np.sqrt(2.0 * cc / np.maximum(denominator, 1e-300)), np.inf)


@dataclass(frozen=True)
class Driver:
    """How fast the driver and the car's actuators move between longitudinal extremes."""

    transition_time: float
    """Width of the zero-phase transient window [s], > 0 (see ``transient.py``)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.transition_time) and self.transition_time > 0):
            raise ValueError(f"Driver.transition_time must be finite and > 0 [s], got {self.transition_time!r}")


def load_car(path: Path) -> tuple[Car, Driver]:
    """Read ``car.toml`` (tables [car], [attitude], [aero], [environment], [driver]).

    Parameters
    ----------
    path : pathlib.Path
        The TOML file; units as in its comments (attitude gradients in deg/g, power in kW).

    Returns
    -------
    tuple of Car and Driver
        The parameters in SI units.
    """
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    try:
        car, aero, att, env = data["car"], data["aero"], data["attitude"], data["environment"]
        g = float(env["gravity"])
        return Car(
            mass=float(car["mass"]),
            power=1e3 * float(car["power_kw"]),
            drivetrain_efficiency=float(car["drivetrain_efficiency"]),
            rear_weight_fraction=float(car["rear_weight_fraction"]),
            friction=float(car["friction"]),
            load_sensitivity=float(car["load_sensitivity"]),
            lift_area=float(aero["lift_area"]),
            downforce_rear_share=float(aero["downforce_rear_share"]),
            drag_area=float(aero["drag_area"]),
            rolling_resistance=float(car["rolling_resistance"]),
            roll_gradient=math.radians(float(att["roll_gradient_deg_per_g"])) / g,
            pitch_gradient=math.radians(float(att["pitch_gradient_deg_per_g"])) / g,
            air_density=float(env["air_density"]),
            gravity=g,
        ), Driver(transition_time=float(data["driver"]["transition_time"]))
    except KeyError as err:
        raise ValueError(f"{path}: missing key {err}") from None
