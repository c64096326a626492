"""Figure of a generated lap: track map, speed, accelerations and the g-g diagram."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tools.lapgen.generate import Lap


def plot_lap(lap: Lap, path: Path) -> None:
    """Save a 2x2 overview figure of ``lap`` to ``path`` (PNG).

    Parameters
    ----------
    lap : Lap
        The generated lap.
    path : pathlib.Path
        Output image file.
    """
    m, g = lap.motion, lap.car.gravity
    kmh = 3.6 * m.speed
    fig, ((ax_map, ax_gg), (ax_v, ax_a)) = plt.subplots(2, 2, figsize=(14, 9), layout="constrained")

    xy = lap.course.position(m.distance)
    dots = ax_map.scatter(xy[:, 0], xy[:, 1], c=kmh, s=1, cmap="viridis")
    ax_map.plot(0.0, 0.0, "k|", ms=14, mew=2)
    fig.colorbar(dots, ax=ax_map, label="speed [km/h]")
    ax_map.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title=f"{lap.course.name}: {lap.course.length:.0f} m")

    nodes = np.arange(len(lap.qss_speed)) * lap.step
    ax_v.plot(nodes, 3.6 * lap.qss_speed, lw=0.8, label="QSS")
    ax_v.plot(m.distance, kmh, lw=1.2, label="with transient")
    ax_v.set(xlabel="distance [m]", ylabel="speed [km/h]", title=f"lap time {m.time[-1]:.2f} s")
    ax_v.legend()

    ax_a.plot(m.time, m.accel[:, 0] / g, lw=0.8, label="a_x")
    ax_a.plot(m.time, m.accel[:, 1] / g, lw=0.8, label="a_y")
    ax_a.set(xlabel="time [s]", ylabel="acceleration [g]", title="body-frame acceleration (gravity excluded)")
    ax_a.legend()

    ax_gg.plot(m.accel[:, 1] / g, m.accel[:, 0] / g, ".", ms=1)
    ax_gg.set(aspect="equal", xlabel="a_y [g]", ylabel="a_x [g]", title="g-g diagram")
    for ax in (ax_map, ax_gg, ax_v, ax_a):
        ax.grid(True, lw=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)
