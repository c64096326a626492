"""Measured servo response of every DOF, with and without the drives' feedforward.

Usage: ``python -m tools.servo_response``. For each DOF: the tracking of a 2 Hz sine (half
the largest amplitude Table 1 allows at 2 Hz; gain error and phase lag beyond the transport
delay), the -3 dB bandwidth of the servo loop (no delay, a tenth of the envelope), and the
peak plant acceleration when the setpoint reverses between +-0.9 of the Table 1
acceleration, relative to that setpoint acceleration. The tables in
``platform_model/README.md`` come from this script.
"""

from __future__ import annotations

import argparse
import platform
from dataclasses import replace

import mujoco
import numpy as np

from platform_model.config import PlantConfig
from platform_model.limits import DOF_NAMES, TABLE_1
from platform_model.plant import PlatformPlant
from platform_model.response import bandwidth_hz, safe_amplitude, sine_response


def reversal_overshoot(plant: PlatformPlant, dof: str, fraction: float = 0.9) -> float:
    """Peak measured acceleration over the setpoint's when it reverses at ``fraction`` of Table 1.

    The setpoint accelerates, decelerates and accelerates back (a C1 curve through rest
    with piecewise-constant acceleration, inside the velocity and position limits).
    """
    i = DOF_NAMES.index(dof)
    period = plant.config.control_period_s
    a = fraction * TABLE_1.acceleration[i]
    n = int(min(0.8 * TABLE_1.velocity[i] / a, 0.5 * np.sqrt(TABLE_1.position[i] / a)) / period)
    profile = [0.0] * 3 + [a] * n + [-a] * (2 * n) + [a] * n + [0.0] * 40
    plant.reset()
    pose, rate, peak = np.zeros(6), np.zeros(6), 0.0
    for value in profile:
        pose[i] += rate[i] * period + 0.5 * value * period**2
        rate[i] += value * period
        plant.command(pose, rate)
        plant.step()
        peak = max(peak, abs(plant.state.acceleration[i]))
    return peak / a


def main(argv: list[str] | None = None) -> None:
    """Print the response tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    print(
        f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, mujoco "
        f"{mujoco.__version__}"
    )
    for feedforward in (True, False):
        config = PlantConfig(feedforward=feedforward)
        plant = PlatformPlant(config)
        loop = PlatformPlant(replace(config, transport_delay_s=0.0, control_period_s=config.physics_timestep_s))
        print(f"\nfeedforward {'on' if feedforward else 'off'}")
        print(
            "| DOF | 2 Hz amplitude | gain error | phase lag beyond the delay | -3 dB bandwidth | acceleration "
            "reversal peak |"
        )
        print("|---|---|---|---|---|---|")
        for dof in DOF_NAMES:
            unit = "m" if dof in ("x", "y", "z") else "rad"
            response = sine_response(plant, dof, 2.0, safe_amplitude(plant, dof, 2.0))
            band = bandwidth_hz(loop, dof, high_hz=100.0)
            band_text = "> 100 Hz" if band >= 100.0 else f"{band:.1f} Hz"
            print(
                f"| {dof} | {response.amplitude:.4f} {unit} | {100 * (response.gain - 1):+.2f} % | "
                f"{response.phase_deg:.1f} deg | "
                f"{band_text} | {reversal_overshoot(plant, dof):.3f} |"
            )


if __name__ == "__main__":
    main()
