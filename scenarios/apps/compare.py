"""Side-by-side runs: algorithms (MPC, washout) and tunings on one scenario and platform.

``cuebench compare [SCENARIO] [--algorithms mpc,washout] [--variant NAME:KEY=VALUE,...]``
runs each algorithm, and each variant (an MPC run with overrides, or ``NAME:FILE.toml``),
into ``DIR/<name>/`` as a normal run, then writes ``DIR/report.md`` with its figures
(:mod:`scenarios.outputs.report`) and ``DIR/compare.rrd``, one recording with all runs together.
``cuebench compare RUN_DIR RUN_DIR ...`` writes the same report from finished runs (any
algorithms, tunings or laps, as long as they share the target) without running anything
(:func:`compare_runs`).
Without a variant, the MPC also runs with a tuning that uses less tilt (``mpc-less-tilt``),
as the paper's Fig. 7 does. The paper raised the weights on angular velocity; in this
formulation the tilt rate is already held below 2.85 deg/s by a constraint, so rate
weights barely change it (5x or 20x heavier: pitch use 43 % -> 42 % on the first 60 s of
the default lap), and the weight that sets how far the platform tilts is the one on the
angles: four times heavier halves the tilt (43 % -> 24 %).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cueing.mpc.config import MpcConfig, MpcWeights
from cueing.optimal.config import OptimalConfig
from cueing.vestibular import CHANNELS
from platform_model.limits import DOF_NAMES, TABLE_1
from scenarios.algorithms import settings_key, spec_class
from scenarios.apps.run import RunResult, run_scenario
from scenarios.config_io import apply_overrides, load_toml, to_dict
from scenarios.errors import InputError
from scenarios.outputs.metrics import metrics_from_dict
from scenarios.outputs.recording import LIMIT_RGB, TARGET_COLOUR, run_colours
from scenarios.outputs.report import write_report
from scenarios.outputs.trace import read_column
from scenarios.scenario import Scenario, run_name, scenario_from_dict, scenario_path

TILT_WEIGHT_FACTOR = 4.0
"""How much heavier the built-in Fig. 7 variant weighs the roll and pitch angles [-]."""


def _less_tilt() -> tuple[str, ...]:
    x, y, z, roll, pitch, yaw = MpcWeights().position
    heavier = (x, y, z, TILT_WEIGHT_FACTOR * roll, TILT_WEIGHT_FACTOR * pitch, yaw)
    return (f"algorithm.mpc.weights.position=[{', '.join(repr(w) for w in heavier)}]",)


LESS_TILT: tuple[str, ...] = _less_tilt()
"""Overrides of the built-in Fig. 7 variant: the default position weights
(:class:`~cueing.mpc.config.MpcWeights`) with roll and pitch :data:`TILT_WEIGHT_FACTOR` times heavier."""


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
    path = scenario_path(name_or_path)
    data = load_toml(path)
    data.setdefault("name", Path(path).stem)
    if lap is not None:
        data["source"] = {"type": "lap", "path": lap, "format": lap_format or "csv"}
        data["name"] = run_name(str(data["name"]), lap)
    return data, str(path)


def _with_algorithm(data: dict[str, Any], kind: str, where: str) -> dict[str, Any]:
    """The scenario with its algorithm switched to ``kind``: its own algorithm when it is of
    that kind, else that kind's defaults planning the same reference point (a fair comparison)."""
    current = scenario_from_dict(data, where).algorithm
    if type(current) is spec_class(kind):
        chosen = current
    elif kind == "optimal" and current.kind == "mpc":  # the optimum of the scenario's own MPC (weights, limits)
        chosen = spec_class(kind)(OptimalConfig(mpc=current.config), reference_point=current.reference_point)
    else:
        chosen = spec_class(kind)(reference_point=current.reference_point)
    return {**data, "algorithm": {"type": kind, **to_dict(chosen)}}


def _variant(spec: str, base: dict[str, Any], where: str) -> tuple[str, dict[str, Any]]:
    if ":" not in spec:
        raise InputError(f"--variant needs NAME:KEY=VALUE[,KEY=VALUE] or NAME:FILE.toml, got '{spec}'")
    name, body = spec.split(":", 1)
    if body.endswith(".toml"):
        data = load_toml(body)
        data.setdefault("name", name)
        return name, data
    return name, apply_overrides(_with_algorithm(base, "mpc", where), _split_overrides(body))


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
    preview_horizons_s: list[float] | None = None,
) -> Comparison:
    """Run the algorithms and variants on one scenario and write the report.

    Parameters
    ----------
    scenario : str
        Library name or TOML file; default the default lap.
    algorithms : list of str
        Algorithm types (``mpc``, ``washout``, ``package.module:Class``); each run is named
        after its settings table (``mpc``, ``washout``, the class name).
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
    preview_horizons_s : list of float, optional
        Also run the MPC with preview at these prediction horizons [s] (``mpc-preview-<N>s``),
        e.g. to see it approach the optimum as the horizon grows.

    Returns
    -------
    Comparison
        The results and the report path.
    """
    algorithms = algorithms or ["mpc", "washout"]
    base, where = _scenario_data(scenario, lap, lap_format)
    base = apply_overrides(base, overrides or [])
    runs: dict[str, dict[str, Any]] = {settings_key(kind): _with_algorithm(base, kind, where) for kind in algorithms}
    for spec in variants or (["mpc-less-tilt:" + ",".join(LESS_TILT)] if "mpc" in algorithms else []):
        name, data = _variant(spec, base, where)
        runs[name] = data
    period = base.get("algorithm", {}).get("mpc", {}).get("control_period_s", MpcConfig().control_period_s)
    for horizon in preview_horizons_s or []:
        steps = int(round(horizon / period))
        spec = f"mpc-preview-{horizon:g}s:algorithm.mpc.preview=true,algorithm.mpc.prediction_horizon={steps}"
        name, data = _variant(spec, base, where)
        runs[name] = data
    runner = run or (lambda s, out, description: run_scenario(s, out))
    out_dir = Path(out_dir)
    results = {}
    for name, data in runs.items():
        built = scenario_from_dict({**data, "name": name}, where)
        results[name] = runner(built, out_dir / name, f"running {name}")
    _combined_recording(out_dir / "compare.rrd", results, base.get("name", scenario))
    path = write_report(out_dir, results, scenario_name=base.get("name", scenario))
    return Comparison(results, path)


def load_run(folder: str | Path) -> RunResult:
    """A finished run read back from its folder (``metrics.json`` and ``trace.parquet``)."""
    folder = Path(folder)
    path = folder / "metrics.json"
    if not path.is_file() or not (folder / "trace.parquet").is_file():
        raise InputError(f"{folder} is not a run folder (no metrics.json and trace.parquet)",
                         fix="give folders written by cuebench run or cuebench compare")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        metrics = metrics_from_dict(data)
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"cannot read the metrics ({exc!r})", source=str(path), fix="run it again") from None
    wall = float(data.get("wall_time_s", math.nan))
    return RunResult(folder, metrics, wall, metrics.duration_s, metrics.notes, data.get("phase_time_s", {}))


def _source_label(source: dict[str, Any]) -> str:
    """What a run replayed, from its scenario summary: the lap file's name, or the manoeuvre."""
    if source.get("type") == "lap":
        return Path(source["path"]).stem if source.get("path") else "the default lap"
    return str(source.get("type", "runs"))


def compare_runs(folders: list[str | Path], out_dir: Path = Path("runs/compare")) -> Comparison:
    """The comparison report of finished runs, without running anything.

    Parameters
    ----------
    folders : list of path
        Run folders (``runs/<name>/``, or the per-run folders of an earlier comparison); the
        folder names label the runs.
    out_dir : pathlib.Path
        Where ``report.md``, its figures and ``compare.rrd`` go.

    Returns
    -------
    Comparison
        The runs read back and the report path.

    Raises
    ------
    InputError
        A folder is not a run, two runs share a name, or the runs do not share the target.
    """
    results: dict[str, RunResult] = {}
    for folder in folders:
        result = load_run(folder)
        name = Path(folder).resolve().name
        if name in results:
            raise InputError(f"two runs are named '{name}'", fix="rename or move one of the run folders")
        results[name] = result
    first_name, first = next(iter(results.items()))
    target = {c: read_column(first.trace_path, f"target_perceived_{c}") for c in CHANNELS}
    for name, result in list(results.items())[1:]:
        for c in CHANNELS:
            other = read_column(result.trace_path, f"target_perceived_{c}")
            if len(other) != len(target[c]) or not np.allclose(other, target[c], atol=1e-9):
                raise InputError(f"runs '{first_name}' and '{name}' have different targets ({c} differs)",
                                 fix="compare runs of the same lap, scaling and duration")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = {r.metrics.scenario.get("name", "") for r in results.values()}
    title = names.pop() if len(names) == 1 else _source_label(first.metrics.scenario.get("source", {}))
    _combined_recording(out_dir / "compare.rrd", results, title)
    path = write_report(out_dir, results, scenario_name=title)
    return Comparison(results, path)


COMPARED_DOFS = ("x", "y", "roll", "pitch", "yaw")
"""The DOFs whose positions the combined recording shows, with their Table 1 limits."""


def _combined_recording(path: Path, results: dict[str, RunResult], title: str) -> None:
    """One recording with every run's perceived cues and DOF positions, each run in its own fixed colour.

    The target is grey in every panel, each run has the colour :func:`run_colours` gives it,
    and the Table 1 position limits are thin red lines named "Table 1 limit".
    """
    rec = rr.RecordingStream("cuebench-compare", recording_id="compare", send_properties=False)
    units = {c: "m/s^2" if c.startswith("f") else "rad/s" for c in CHANNELS}
    dof_units = {d: "m" if d in ("x", "y", "z") else "deg" for d in DOF_NAMES}
    views = [rrb.TimeSeriesView(origin=f"/{c}", name=f"perceived {c} [{units[c]}]") for c in CHANNELS]
    views += [rrb.TimeSeriesView(origin=f"/{d}", name=f"{d} [{dof_units[d]}]") for d in COMPARED_DOFS]
    rec.save(str(path), default_blueprint=rrb.Blueprint(rrb.Grid(*views)))
    rec.send_recording_name(f"compare on {title}: {', '.join(results)}")
    colours = run_colours(results)
    for c in CHANNELS:
        rec.log(f"/{c}/target", rr.SeriesLines(names="target (perceived)", colors=[TARGET_COLOUR]), static=True)
    for d in COMPARED_DOFS:
        for side in ("limit_low", "limit_high"):
            style = rr.SeriesLines(names="Table 1 limit", colors=[LIMIT_RGB], widths=[0.75])
            rec.log(f"/{d}/{side}", style, static=True)
    for name in results:
        for entity in (*CHANNELS, *COMPARED_DOFS):
            rec.log(f"/{entity}/{name}", rr.SeriesLines(names=name, colors=[colours[name]]), static=True)
    first = next(iter(results.values()))
    time = read_column(first.trace_path, "time_s")
    index = [rr.TimeColumn("time", duration=time)]

    def send(entity: str, t: list, values: np.ndarray) -> None:
        rec.send_columns(entity, indexes=t, columns=rr.Scalars.columns(scalars=values))

    for c in CHANNELS:
        send(f"/{c}/target", index, read_column(first.trace_path, f"target_perceived_{c}"))
    ends = [rr.TimeColumn("time", duration=np.array([time[0], time[-1]]))]
    for d in COMPARED_DOFS:
        bound = TABLE_1.dof(d).position * (1.0 if dof_units[d] == "m" else np.degrees(1.0))
        send(f"/{d}/limit_low", ends, np.full(2, -bound))
        send(f"/{d}/limit_high", ends, np.full(2, bound))
    for name, result in results.items():
        t = [rr.TimeColumn("time", duration=read_column(result.trace_path, "time_s"))]
        for c in CHANNELS:
            send(f"/{c}/{name}", t, read_column(result.trace_path, f"platform_perceived_{c}"))
        for d in COMPARED_DOFS:
            values = read_column(result.trace_path, f"pos_{d}")
            send(f"/{d}/{name}", t, values if dof_units[d] == "m" else np.degrees(values))
    rec.flush()
    rec.disconnect()
