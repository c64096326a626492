"""Side-by-side runs: algorithms (MPC, washout) and tunings on one scenario and platform.

``cuebench compare [SCENARIO] [--algorithms mpc,washout] [--variant NAME:KEY=VALUE,...]``
runs each algorithm, and each variant (an MPC run with overrides, or ``NAME:FILE.toml``),
into ``DIR/<name>/`` as a normal run, then writes ``DIR/report.md`` with its figures
(:mod:`scenarios.outputs.report`) and ``DIR/compare.rrd``, one recording with all runs together.
Without a variant, the MPC also runs with a tuning that uses less tilt (``mpc-less-tilt``),
as the paper's Fig. 7 does. The paper raised the weights on angular velocity; in this
formulation the tilt rate is already held below 2.85 deg/s by a constraint, so rate
weights barely change it (5x or 20x heavier: pitch use 43 % -> 42 % on the first 60 s of
the default lap), and the weight that sets how far the platform tilts is the one on the
angles: four times heavier halves the tilt (43 % -> 24 %).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cueing.vestibular import CHANNELS
from scenarios.config_io import apply_overrides, load_toml
from scenarios.errors import InputError
from scenarios.outputs.report import write_report
from scenarios.apps.run import RunResult, run_scenario
from scenarios.scenario import ALGORITHMS, Scenario, library, scenario_from_dict
from scenarios.outputs.trace import read_column

LESS_TILT: tuple[str, ...] = ("algorithm.mpc.weights.position=[0.0142, 0.187, 10.0, 92.4, 115.2, 0.0989]",)
"""Overrides of the built-in Fig. 7 variant: roll and pitch angle weights four times heavier."""


@dataclass(frozen=True)
class Comparison:
    """The runs of a comparison and where its report is.

    Parameters
    ----------
    results : dict of str to RunResult
        Run name -> result, in report order.
    path : pathlib.Path
        The Markdown report.
    """

    results: dict[str, RunResult]
    path: Path


def _scenario_data(name_or_path: str, lap: str | None, lap_format: str | None) -> tuple[dict[str, Any], str]:
    shipped = library()
    path = shipped.get(name_or_path, Path(name_or_path))
    if not Path(path).exists():
        raise InputError(f"no scenario '{name_or_path}'", fix=f"use a file, or one of: {', '.join(shipped)}")
    data = load_toml(path)
    data.setdefault("name", Path(path).stem)
    if lap is not None:
        data["source"] = {"type": "lap", "path": lap, "format": lap_format or "csv"}
    return data, str(path)


def _with_algorithm(data: dict[str, Any], kind: str) -> dict[str, Any]:
    """The scenario with its algorithm switched to ``kind`` (keeping that algorithm's table)."""
    if kind not in ALGORITHMS:
        raise InputError(f"unknown algorithm '{kind}'", fix=f"use {', '.join(ALGORITHMS)}")
    table = dict(data.get("algorithm", {}))
    keep = {"type": kind, "reference_point": table.get("reference_point", "eye")}
    if kind in table:
        keep[kind] = table[kind]
    if kind == "mpc" and "backend" in table:
        keep["backend"] = table["backend"]
    return {**data, "algorithm": keep}


def _variant(spec: str, base: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    if ":" not in spec:
        raise InputError(f"--variant needs NAME:KEY=VALUE[,KEY=VALUE] or NAME:FILE.toml, got '{spec}'")
    name, body = spec.split(":", 1)
    if body.endswith(".toml"):
        data = load_toml(body)
        data.setdefault("name", name)
        return name, data
    return name, apply_overrides(_with_algorithm(base, "mpc"), _split_overrides(body))


def _split_overrides(body: str) -> list[str]:
    """Split ``a=1,b=[1,2]`` at the commas that are not inside brackets."""
    items, depth, current = [], 0, ""
    for char in body:
        depth += char == "["
        depth -= char == "]"
        if char == "," and depth == 0:
            items.append(current)
            current = ""
        else:
            current += char
    if current:
        items.append(current)
    return [item.strip() for item in items if item.strip()]


def compare(
    scenario: str = "lap",
    algorithms: list[str] | None = None,
    variants: list[str] | None = None,
    overrides: list[str] | None = None,
    out_dir: Path = Path("runs/compare"),
    lap: str | None = None,
    lap_format: str | None = None,
    run: Callable[[Scenario, Path, str], RunResult] | None = None,
) -> Comparison:
    """Run the algorithms and variants on one scenario and write the report.

    Parameters
    ----------
    scenario : str
        Library name or TOML file; default the default lap.
    algorithms : list of str
        ``mpc`` and/or ``washout``.
    variants : list of str
        Extra MPC runs, ``NAME:KEY=VALUE,...`` or ``NAME:FILE.toml``. None or empty adds
        the built-in ``mpc-less-tilt`` variant.
    overrides : list of str
        ``--set`` items applied to every run.
    out_dir : pathlib.Path
        Output folder.
    lap, lap_format : str, optional
        Replay this lap file instead.
    run : callable, optional
        ``run(scenario, out_dir, description) -> RunResult``; :func:`run_scenario` by default.

    Returns
    -------
    Comparison
        The results and the report path.
    """
    algorithms = algorithms or ["mpc", "washout"]
    base, where = _scenario_data(scenario, lap, lap_format)
    base = apply_overrides(base, overrides or [])
    runs: dict[str, dict[str, Any]] = {kind: _with_algorithm(base, kind) for kind in algorithms}
    for spec in variants or (["mpc-less-tilt:" + ",".join(LESS_TILT)] if "mpc" in algorithms else []):
        name, data = _variant(spec, base)
        runs[name] = data
    runner = run or (lambda s, out, description: run_scenario(s, out))
    out_dir = Path(out_dir)
    results = {}
    for name, data in runs.items():
        built = scenario_from_dict({**data, "name": name}, where)
        results[name] = runner(built, out_dir / name, f"running {name}")
    _combined_recording(out_dir / "compare.rrd", results)
    path = write_report(out_dir, results, scenario_name=base.get("name", scenario))
    return Comparison(results, path)


def _combined_recording(path: Path, results: dict[str, RunResult]) -> None:
    """One recording with every run's perceived cues, surge and pitch, viewed together."""
    rec = rr.RecordingStream("cuebench-compare", recording_id="compare", send_properties=False)
    views = [rrb.TimeSeriesView(origin="/", contents=[f"/{c}/**"], name=f"perceived {c}") for c in CHANNELS[:2]]
    views += [rrb.TimeSeriesView(origin="/", contents=["/x/**"], name="surge x [m]"), rrb.TimeSeriesView(origin="/", contents=["/pitch/**"], name="pitch [deg]")]
    rec.save(str(path), default_blueprint=rrb.Blueprint(rrb.Vertical(*views)))
    first = next(iter(results.values()))
    time = read_column(first.trace_path, "time_s")
    index = [rr.TimeColumn("time", duration=time)]
    for c in CHANNELS:
        rec.send_columns(f"/{c}/target", indexes=index, columns=rr.Scalars.columns(scalars=read_column(first.trace_path, f"target_perceived_{c}")))
    for name, result in results.items():
        t = [rr.TimeColumn("time", duration=read_column(result.trace_path, "time_s"))]
        for c in CHANNELS:
            rec.send_columns(f"/{c}/{name}", indexes=t, columns=rr.Scalars.columns(scalars=read_column(result.trace_path, f"platform_perceived_{c}")))
        rec.send_columns(f"/x/{name}", indexes=t, columns=rr.Scalars.columns(scalars=read_column(result.trace_path, "pos_x")))
        rec.send_columns(f"/pitch/{name}", indexes=t, columns=rr.Scalars.columns(scalars=np.degrees(read_column(result.trace_path, "pos_pitch"))))
    rec.flush()
    rec.disconnect()
