"""Measure the servo tracking of each DOF: 2 Hz gain/phase and the -3 dB bandwidth.

Usage: ``python -m tools.servo_response``. The 2 Hz figures use the default plant
(100 Hz setpoints with Hermite interpolation, 20 ms transport delay removed from the
phase); the bandwidth uses 1 kHz setpoints and no delay, so it measures the servo loop
itself. The table goes into ``platform_model/README.md``.
"""

from __future__ import annotations

from platform_model.config import PlantConfig
from platform_model.limits import DOF_NAMES
from platform_model.plant import PlatformPlant
from platform_model.response import bandwidth_hz, sine_response


def main() -> None:
    """Print the response table."""
    plant = PlatformPlant()
    servo_only = PlatformPlant(PlantConfig(control_period_s=0.001, transport_delay_s=0.0))
    print(f"{'DOF':6s} {'2 Hz amplitude':>15s} {'gain error %':>13s} {'phase lag deg':>14s} {'-3 dB bandwidth Hz':>19s}")
    for dof in DOF_NAMES:
        r = sine_response(plant, dof, 2.0)
        unit = "m" if dof in ("x", "y", "z") else "rad"
        print(
            f"{dof:6s} {r.amplitude:11.4f} {unit:3s} {100 * (r.gain - 1):13.2f} {r.phase_deg:14.2f} "
            f"{bandwidth_hz(servo_only, dof):19.1f}"
        )


if __name__ == "__main__":
    main()
