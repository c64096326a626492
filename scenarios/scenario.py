"""Scenarios: what to replay, how to cue it, on which platform - from TOML files.

A scenario file has these tables (all optional but ``[source]``)::

    name = "lap"
    description = "..."
    duration_s = 60.0            # cut the source (optional)

    [source]                     # type = lap | step | ramp | sine | chirp | braking | slalom | double_lane_change
    type = "lap"                 # the other keys are the source's fields
    path = ""                    # lap: empty = the embedded default lap

    [scaling]                    # scenarios.targets.CueScaling
    [algorithm]                  # type = mpc | washout | package.module:Class; reference_point = eye | pivot
    [algorithm.mpc]              # cueing.mpc.config.MpcConfig (nested: weights, vestibular)
    [algorithm.washout]          # cueing.washout.WashoutConfig
                                 # (any algorithm: [algorithm.<name>], see scenarios.algorithms)
    [plant]                      # platform_model.config.PlantConfig
    [envelope]                   # scenarios.envelope.EnvelopeConfig
    [output]                     # record = true (write run.rrd)

The shipped library is ``scenarios/library/*.toml``; ``--set key.sub=value`` overrides any
entry on the command line.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from platform_model.config import PlantConfig
from scenarios.algorithms import AlgorithmSpec, algorithm_spec, settings_key
from scenarios.config_io import apply_overrides, from_dict, load_toml, to_dict
from scenarios.envelope import EnvelopeConfig
from scenarios.errors import InputError
from scenarios.sources.lap import LapFile
from scenarios.sources.synthetic import SYNTHETIC
from scenarios.targets import CueScaling

LIBRARY: Path = Path(str(resources.files("scenarios") / "library"))
"""Folder of the shipped scenarios."""

SOURCES: dict[str, type] = {"lap": LapFile, **SYNTHETIC}
"""Source types by the name used in ``[source] type``."""


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario.

    Parameters
    ----------
    name : str
        Short name (also the default output folder).
    description : str
        One line on what it shows.
    source : MotionSource
        The vehicle motion (a lap file or a synthetic manoeuvre).
    scaling : CueScaling
        Vehicle-to-target scaling.
    algorithm : AlgorithmSpec
        The cueing algorithm (class and settings).
    reference_point : {"eye", "pivot"}
        The point whose motion the algorithm plans: the driver's eye (default) or the
        pivot of the tilt column.
    plant : PlantConfig
        The platform plant.
    envelope : EnvelopeConfig
        The safety envelope.
    duration_s : float or None
        Cut the source to this length [s].
    record : bool
        Write the rerun recording.
    """

    name: str
    description: str
    source: Any
    scaling: CueScaling = field(default_factory=CueScaling)
    algorithm: AlgorithmSpec = field(default_factory=lambda: AlgorithmSpec.of("mpc"))
    reference_point: Literal["eye", "pivot"] = "eye"
    plant: PlantConfig = field(default_factory=PlantConfig)
    envelope: EnvelopeConfig = field(default_factory=EnvelopeConfig)
    duration_s: float | None = None
    record: bool = True

    def summary(self) -> dict[str, Any]:
        """The scenario as plain data (for metrics.json and reports)."""
        source_type = next((k for k, v in SOURCES.items() if isinstance(self.source, v)), type(self.source).__name__)
        data = to_dict(self)
        data["source"] = {"type": source_type, **to_dict(self.source)}
        describe = getattr(self.algorithm, "summary", None)  # any object with build() may stand in for a spec
        data["algorithm"] = describe() if describe is not None else {"type": type(self.algorithm).__name__}
        return data


def _typed(table: dict[str, Any], registry: dict[str, type], where: str) -> Any:
    table = dict(table)
    kind = table.pop("type", None)
    if kind not in registry:
        raise InputError(f"{where}.type must be one of {', '.join(registry)}, got {kind!r}")
    return from_dict(registry[kind], table, f"{where}")


def scenario_from_dict(data: dict[str, Any], where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (see the module docstring for the layout)."""
    data = dict(data)
    known = {f.name for f in dataclasses.fields(Scenario)} - {"reference_point", "record"} | {"output"}
    unknown = set(data) - known
    if unknown:
        raise InputError(f"unknown top-level keys {sorted(unknown)} in {where}", fix=f"known: {sorted(known)}")
    if "source" not in data:
        raise InputError(f"{where} has no [source] table", fix='add [source] with type = "lap" (or a synthetic source)')
    algorithm_table = dict(data.get("algorithm", {}))
    kind = algorithm_table.pop("type", "mpc")
    reference_point = algorithm_table.pop("reference_point", "eye")
    if reference_point not in ("eye", "pivot"):
        raise InputError(f"algorithm.reference_point must be 'eye' or 'pivot', got {reference_point!r}")
    spec = algorithm_spec(kind, algorithm_table.pop(settings_key(kind), {}) if isinstance(kind, str) else {})
    if algorithm_table:
        moved = " (the MPC's backend is now algorithm.mpc.backend)" if "backend" in algorithm_table else ""
        raise InputError(f"unknown keys in [algorithm]: {sorted(algorithm_table)}{moved}",
                         fix=f"[algorithm] takes type, reference_point and the table [algorithm.{settings_key(kind)}]")
    output = dict(data.get("output", {}))
    record = output.pop("record", True)
    if output or not isinstance(record, bool):
        raise InputError(f"[output] takes only record = true/false, got {data.get('output')!r}")
    kwargs: dict[str, Any] = {
        "name": str(data.get("name", "scenario")),
        "description": str(data.get("description", "")),
        "source": _typed(data["source"], SOURCES, "source"),
        "algorithm": spec,
        "reference_point": reference_point,
        "record": record,
    }
    for key, cls in (("scaling", CueScaling), ("plant", PlantConfig), ("envelope", EnvelopeConfig)):
        if key in data:
            kwargs[key] = from_dict(cls, data[key], key)
    if data.get("duration_s") is not None:
        duration = data["duration_s"]
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or duration <= 0:
            raise InputError(f"duration_s must be a positive number, got {duration!r}")
        kwargs["duration_s"] = float(duration)
    return Scenario(**kwargs)


def library() -> dict[str, Path]:
    """The shipped scenarios by name."""
    return {path.stem: path for path in sorted(LIBRARY.glob("*.toml"))}


def scenario_path(name_or_path: str) -> Path:
    """The file of a library name (``cuebench list``) or a path; a misspelt name gets did-you-mean."""
    shipped = library()
    if name_or_path in shipped:
        return shipped[name_or_path]
    if Path(name_or_path).suffix == ".toml" or Path(name_or_path).exists():
        return Path(name_or_path)
    close = difflib.get_close_matches(name_or_path, list(shipped), n=3)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    raise InputError(f"no scenario '{name_or_path}'", fix=f"{hint}use a TOML file, or one of: {', '.join(shipped)}")


def load_scenario(
    name_or_path: str = "lap", overrides: list[str] | None = None, lap: str | None = None, lap_format: str | None = None
) -> Scenario:
    """Load a scenario from the library or a file, with overrides.

    Parameters
    ----------
    name_or_path : str
        A library name (``cuebench list``) or a path to a TOML file.
    overrides : list of str, optional
        ``key.sub=value`` items.
    lap : str, optional
        Replace the source by this lap file.
    lap_format : str, optional
        Format of ``lap`` (``csv``, ``forza``, ``tum``, ``iac``).

    Returns
    -------
    Scenario
        The validated scenario.
    """
    path = scenario_path(name_or_path)
    data = load_toml(path)
    if lap is not None:
        data["source"] = {"type": "lap", "path": lap, "format": lap_format or "csv"}
    elif lap_format is not None:
        raise InputError("--format needs --lap")
    data = apply_overrides(data, overrides or [])
    data.setdefault("name", path.stem)
    if lap is not None:
        data["name"] = run_name(str(data["name"]), lap)
    return scenario_from_dict(data, str(path))


def run_name(scenario_name: str, lap: str) -> str:
    """The name of a scenario replaying ``lap``: the lap's file name (after the scenario's, unless the default)."""
    stem = Path(lap).stem
    return stem if scenario_name == "lap" else f"{scenario_name}-{stem}"
