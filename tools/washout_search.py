"""Random search of the classical washout's tuning on the default lap.

Usage: ``python -m tools.washout_search [--candidates 60] [--seed 6] [--jobs 2]``. Each
candidate draws the surge and sway high-pass frequencies and gains, the tilt low-pass
frequencies and the roll and pitch high-pass frequencies and gains (ranges in
:data:`RANGES`), runs the scenario ``lap-washout`` with them through the whole closed loop
(MuJoCo plant, safety envelope) and is *feasible* when the envelope never had to step in
and the plant never left Table 1: only then is the baseline compared fairly with the MPC,
which keeps its workspace by itself. It prints a Markdown table of the feasible candidates,
best first (by the smaller of the f_x and f_y correlations), and of the best infeasible
ones, so the price of the workspace is visible. The shipped defaults
(:class:`cueing.washout.WashoutConfig`) come from this search; ``docs/comparison.md`` has
its table.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from tempfile import TemporaryDirectory

import numpy as np

from scenarios.apps.run import run_scenario
from scenarios.scenario import load_scenario

RANGES: dict[str, tuple[float, float, bool]] = {
    "surge.natural_frequency_rad_s": (0.7, 4.0, True),
    "surge.break_frequency_rad_s": (0.1, 1.5, True),
    "surge.gain": (0.3, 1.0, False),
    "sway.natural_frequency_rad_s": (0.7, 4.0, True),
    "sway.break_frequency_rad_s": (0.1, 1.5, True),
    "sway.gain": (0.3, 1.0, False),
    "tilt_pitch.natural_frequency_rad_s": (0.5, 5.0, True),
    "tilt_roll.natural_frequency_rad_s": (0.5, 5.0, True),
    "roll.natural_frequency_rad_s": (0.3, 3.0, True),
    "roll.gain": (0.2, 1.0, False),
    "pitch.natural_frequency_rad_s": (0.3, 3.0, True),
    "pitch.gain": (0.2, 1.0, False),
}
"""Searched washout settings: (low, high, log-uniform) [rad/s or -]."""


@dataclass(frozen=True)
class Candidate:
    """One evaluated tuning.

    Parameters
    ----------
    settings : dict
        The drawn values by :data:`RANGES` key [rad/s or -].
    correlation_f_x, correlation_f_y : float
        Perceived vs. target specific force correlation [-].
    envelope_interventions : int
        Steps at which the envelope changed a DOF's setpoint [-].
    violations : int
        Steps with a DOF outside Table 1 in the plant [-].
    peak_tilt_rate_deg_s : float
        Largest roll or pitch rate of the platform [deg/s].
    """

    settings: dict[str, float]
    correlation_f_x: float
    correlation_f_y: float
    envelope_interventions: int
    violations: int
    peak_tilt_rate_deg_s: float

    @property
    def feasible(self) -> bool:
        """Neither an envelope intervention nor a violation."""
        return self.envelope_interventions == 0 and self.violations == 0

    @property
    def score(self) -> float:
        """The smaller of the two correlations (NaN counts as worst)."""
        worst = min(self.correlation_f_x, self.correlation_f_y)
        return worst if math.isfinite(worst) else -math.inf


def draw(rng: np.random.Generator) -> dict[str, float]:
    """One tuning from :data:`RANGES`."""
    return {
        key: float(10 ** rng.uniform(math.log10(low), math.log10(high)) if log else rng.uniform(low, high))
        for key, (low, high, log) in RANGES.items()
    }


def evaluate(settings: dict[str, float], duration_s: float | None = None) -> Candidate:
    """Run ``lap-washout`` with ``settings`` (no recording) and summarise it."""
    sets = ["output.record=false"] + [f"algorithm.washout.{key}={value!r}" for key, value in settings.items()]
    if duration_s is not None:
        sets.append(f"duration_s={duration_s}")
    with TemporaryDirectory() as tmp:
        metrics = run_scenario(load_scenario("lap-washout", sets), tmp).metrics
    return Candidate(
        settings,
        metrics.channels["f_x"].correlation,
        metrics.channels["f_y"].correlation,
        sum(d.envelope_interventions for d in metrics.dofs.values()),
        metrics.total_violations,
        metrics.peak_tilt_rate_deg_s,
    )


def search(candidates: int, seed: int, jobs: int = 1, duration_s: float | None = None) -> list[Candidate]:
    """Draw and evaluate ``candidates`` tunings, best first (feasible ones before the rest)."""
    rng = np.random.default_rng(seed)
    drawn = [draw(rng) for _ in range(candidates)]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(evaluate, drawn, [duration_s] * len(drawn)))
    else:
        results = [evaluate(settings, duration_s) for settings in drawn]
    return sorted(results, key=lambda c: (not c.feasible, -c.score))


def table(results: list[Candidate], rows: int = 5) -> str:
    """Markdown table of the best ``rows`` feasible and best ``rows`` infeasible candidates."""
    keys = list(RANGES)
    head = (
        "| feasible | corr f_x | corr f_y | interventions | violations | peak tilt rate [deg/s] | "
        + " | ".join(keys)
        + " |"
    )
    lines = [head, "|" + "---|" * (6 + len(keys))]
    chosen = [c for c in results if c.feasible][:rows] + [c for c in results if not c.feasible][:rows]
    for c in chosen:
        values = " | ".join(f"{c.settings[k]:.3g}" for k in keys)
        lines.append(
            f"| {'yes' if c.feasible else 'no'} | {c.correlation_f_x:.3f} | {c.correlation_f_y:.3f} | "
            f"{c.envelope_interventions} | {c.violations} | {c.peak_tilt_rate_deg_s:.2f} | {values} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Run the search and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidates", type=int, default=60, help="tunings to draw")
    parser.add_argument("--seed", type=int, default=6, help="seed of the numpy Generator")
    parser.add_argument("--jobs", type=int, default=2, help="parallel runs")
    args = parser.parse_args(argv)
    results = search(args.candidates, args.seed, args.jobs)
    feasible = sum(c.feasible for c in results)
    print(f"{feasible} of {len(results)} candidates feasible (seed {args.seed})\n")
    print(table(results))


if __name__ == "__main__":
    main()
