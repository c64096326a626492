"""The comparison report: a Markdown file with a metrics table and the paper's figures as PNGs.

- Table: one column per run; per channel RMSE, correlation and lag of perceived vs. target;
  per DOF the peak use of the Table 1 position, velocity and acceleration limits with the
  violations measured in the plant and the envelope's clamps; tilt rate; solver time.
- Fig. 5: perceived longitudinal specific force (target vs. platform), surge displacement
  and pitch angle, per run, over the first minute (the paper's tracking figure).
- Fig. 6: frequency content (Welch power spectral density) of the two contributions to
  the platform's perceived longitudinal specific force: pitch (tilt, ``-g sin(pitch)``) and
  translation (the rest of the eye-point accelerometer's x reading), each perceived.
- Fig. 7: the MPC runs with different tunings: perceived tracking and pitch angle.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

from cueing.vestibular import CHANNELS, GRAVITY, REST_STIMULUS, perceive  # noqa: E402
from platform_model.limits import DOF_NAMES  # noqa: E402
from scenarios.apps.run import RunResult  # noqa: E402
from scenarios.outputs.metrics import scaling_text  # noqa: E402
from scenarios.outputs.trace import read_column  # noqa: E402


def _col(result: RunResult, name: str) -> np.ndarray:
    return read_column(result.trace_path, name)


def metrics_rows(results: dict[str, RunResult]) -> list[tuple[str, list[float | None]]]:
    """The table rows: (metric name, one number per run); every number finite, ``None`` for an idle channel."""
    rows: list[tuple[str, list[float | None]]] = []
    ms = {name: r.metrics for name, r in results.items()}
    for c in CHANNELS:
        rows.append((f"{c} correlation [-]", [m.channels[c].correlation for m in ms.values()]))
        rows.append((f"{c} gain [-]", [m.channels[c].gain for m in ms.values()]))
        rows.append((f"{c} normalised error [-]", [m.channels[c].normalised_error for m in ms.values()]))
        rows.append((f"{c} RMSE [{'m/s^2' if c.startswith('f') else 'rad/s'}]", [m.channels[c].rmse for m in ms.values()]))
        rows.append((f"{c} lag [s]", [m.channels[c].lag_s for m in ms.values()]))
    for d in DOF_NAMES:
        for quantity in ("position", "velocity", "acceleration"):
            rows.append((f"{d} peak {quantity} use [%]", [100 * getattr(m.dofs[d], quantity).peak_fraction for m in ms.values()]))
        rows.append((f"{d} violations (plant) [-]", [float(sum(getattr(m.dofs[d], q).violations for q in ("position", "velocity", "acceleration"))) for m in ms.values()]))
        rows.append((f"{d} envelope clamps [-]", [float(m.dofs[d].envelope_interventions) for m in ms.values()]))
    rows.append(("peak tilt rate [deg/s]", [m.peak_tilt_rate_deg_s for m in ms.values()]))
    threshold = next(iter(ms.values())).tilt_rate_threshold_deg_s
    rows.append((f"time above the {threshold:g} deg/s tilt-rate threshold [s]", [m.time_above_tilt_threshold_s for m in ms.values()]))
    rows.append(("solve time median [ms]", [1e3 * m.solver.median_s for m in ms.values()]))
    rows.append(("solve time p99 [ms]", [1e3 * m.solver.p99_s for m in ms.values()]))
    rows.append(("solve time max [ms]", [1e3 * m.solver.max_s for m in ms.values()]))
    return rows


def _cell(value: float | None) -> str:
    if value is None:
        return "n/a"
    return f"{value:.3f}" if abs(value) < 1000 else f"{value:.0f}"


WINDOW_S = 60.0
"""Time-series figures show the first minute, so the events stay readable."""


def _window(result: RunResult, name: str) -> np.ndarray:
    values = _col(result, name)
    return values[: int(round(WINDOW_S / 0.01))]


def _figure5(results: dict[str, RunResult], path: Path) -> None:
    fig, axes = plt.subplots(3, len(results), figsize=(5.5 * len(results), 8), sharex=True, squeeze=False)
    for col, (name, result) in enumerate(results.items()):
        t = _window(result, "time_s")
        ax = axes[:, col]
        ax[0].plot(t, _window(result, "target_perceived_f_x"), label="target (perceived)")
        ax[0].plot(t, _window(result, "platform_perceived_f_x"), label="platform (perceived)")
        fx = result.metrics.channels["f_x"]
        ax[0].set_title(f"{name}: r = {_cell(fx.correlation)}, gain = {_cell(fx.gain)}")
        ax[0].set_ylabel("perceived f_x [m/s^2]")
        ax[0].legend(loc="upper right", fontsize=8)
        ax[1].plot(t, _window(result, "pos_x"), color="tab:green")
        ax[1].axhline(0.5, color="tab:red", lw=0.8)
        ax[1].axhline(-0.5, color="tab:red", lw=0.8)
        ax[1].set_ylabel("surge x [m]")
        ax[2].plot(t, np.degrees(_window(result, "pos_pitch")), color="tab:purple")
        ax[2].set_ylabel("pitch [deg]")
        ax[2].set_xlabel("time [s]")
    fig.suptitle("Fig. 5: perceived longitudinal tracking, surge displacement and pitch (tilt)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def tilt_and_translation(result: RunResult, period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Perceived contributions of tilt and of translation to the platform's f_x."""
    f_x = _col(result, "platform_f_x")
    tilt = -GRAVITY * np.sin(_col(result, "pos_pitch"))
    parts = []
    for part in (tilt, f_x - tilt):
        stimulus = np.tile(REST_STIMULUS, (len(part), 1))
        stimulus[:, 0] = part
        parts.append(perceive(stimulus, period_s)[:, 0])
    return parts[0], parts[1]


def _figure6(results: dict[str, RunResult], path: Path, period_s: float) -> None:
    fig, axes = plt.subplots(1, len(results), figsize=(5.5 * len(results), 4), sharey=True, squeeze=False)
    for ax, (name, result) in zip(axes[0], results.items()):
        tilt, translation = tilt_and_translation(result, period_s)
        target = _col(result, "target_perceived_f_x")
        segment = min(4096, len(target))
        for data, label in ((target, "target"), (tilt, "pitch (tilt)"), (translation, "longitudinal (translation)")):
            freq, power = signal.welch(data - data.mean(), fs=1.0 / period_s, nperseg=segment)
            ax.loglog(freq[1:], power[1:], label=label)
        ax.set_title(name)
        ax.set_xlabel("frequency [Hz]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("PSD of perceived f_x [(m/s^2)^2/Hz]")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Fig. 6: frequency content of the pitch and longitudinal contributions to perceived f_x")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _figure7(results: dict[str, RunResult], path: Path) -> None:
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    first = next(iter(results.values()))
    t = _window(first, "time_s")
    axes[0].plot(t, _window(first, "target_perceived_f_x"), color="black", lw=1.0, label="target (perceived)")
    for name, result in results.items():
        axes[0].plot(_window(result, "time_s"), _window(result, "platform_perceived_f_x"), label=name)
        axes[1].plot(_window(result, "time_s"), np.degrees(_window(result, "pos_pitch")), label=name)
    axes[0].set_ylabel("perceived f_x [m/s^2]")
    axes[1].set_ylabel("pitch [deg]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8)
    fig.suptitle("Fig. 7: two MPC tunings, with different use of the platform")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(out_dir: Path, results: dict[str, RunResult], scenario_name: str, period_s: float = 0.01) -> Path:
    """Write ``report.md`` and its figures into ``out_dir``; return the report's path."""
    out_dir = Path(out_dir)
    _figure5(results, out_dir / "fig5_tracking.png")
    _figure6(results, out_dir / "fig6_frequency.png", period_s)
    mpc_runs = {name: r for name, r in results.items() if r.metrics.scenario.get("algorithm", {}).get("type") == "mpc"}
    figures = ["fig5_tracking.png", "fig6_frequency.png"]
    if len(mpc_runs) >= 2:
        _figure7(mpc_runs, out_dir / "fig7_tunings.png")
        figures.append("fig7_tunings.png")
    names = list(results)
    lines = [
        f"# Comparison on `{scenario_name}`",
        "",
        "Perceived motion of the platform (measured at the eye in the MuJoCo plant) against the",
        "perceived target; the same scaled target, platform and safety envelope for every run.",
        "",
        "| metric | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for label, values in metrics_rows(results):
        lines.append(f"| {label} | " + " | ".join(_cell(v) for v in values) + " |")
    lines += ["", *sorted({scaling_text(r.metrics) for r in results.values()})]
    lines += ["", "Runs: " + ", ".join(f"`{name}/`" for name in names) + " (each with `run.rrd`, `trace.parquet`, `metrics.json`); all together: `compare.rrd`.", ""]
    lines += [f"![{figure}]({figure})" for figure in figures]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
