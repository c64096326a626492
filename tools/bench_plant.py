"""Benchmark of the platform plant alone: physics steps and control periods per second.

Usage: ``python -m tools.bench_plant [--seconds 20]``. Prints a table; the rig holds a
slow multi-DOF sine so the servos, limits and sensors all work.
"""

from __future__ import annotations

import argparse
import platform
import time

import mujoco
import numpy as np

from platform_model.plant import PlatformPlant


def _sine_pose(t: float) -> tuple[np.ndarray, np.ndarray]:
    amplitude = np.array([0.2, 0.2, 0.05, 0.05, 0.05, 0.1])
    w = 2 * np.pi * 0.5
    return amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per measurement")
    args = parser.parse_args(argv)
    plant = PlatformPlant()
    period = plant.config.control_period_s
    periods = int(round(args.seconds / period))

    plant.reset()
    start = time.perf_counter()
    mujoco.mj_step(plant.model, plant.data, nstep=periods * plant.substeps)
    raw = time.perf_counter() - start

    plant.reset()
    start = time.perf_counter()
    for k in range(periods):
        pose, rate = _sine_pose((k + 1) * period)
        plant.command(pose, rate)
        plant.step()
    loop = time.perf_counter() - start

    print(
        f"machine: {platform.processor() or platform.machine()}, {platform.python_implementation()} "
        f"{platform.python_version()}, mujoco {mujoco.__version__}"
    )
    print(f"{'what':44s} {'per second':>14s} {'us each':>10s} {'x real time':>12s}")
    steps = periods * plant.substeps
    print(
        f"{'mj_step (nstep, raw physics)':44s} {steps / raw:14,.0f} {raw / steps * 1e6:10.2f} "
        f"{args.seconds / raw:12.1f}"
    )
    print(
        f"{'physics steps inside command()+step()':44s} {steps / loop:14,.0f} {loop / steps * 1e6:10.2f} "
        f"{args.seconds / loop:12.1f}"
    )
    print(
        f"{'control periods (command + 10 x 1 ms + read)':44s} {periods / loop:14,.0f} "
        f"{loop / periods * 1e6:10.2f} {args.seconds / loop:12.1f}"
    )


if __name__ == "__main__":
    main()
