"""Scenarios: what to replay, how to cue it, on which platform - from TOML files.

A scenario file has these tables (all optional but ``[source]``)::

    name = "lap"
    description = "..."
    duration_s = 60.0            # cut the source (optional)

    [source]                     # type = lap | step | ramp | sine | chirp | braking | slalom | double_lane_change
    type = "lap"                 # the other keys are the source's fields
    path = ""                    # lap: empty = the embedded default lap

    [scaling]                    # scenarios.targets.CueScaling
    [algorithm]                  # type = mpc | washout | optimal; reference_point = eye | pivot
    [algorithm.mpc]              # cueing.mpc.config.MpcConfig (nested: weights, vestibular)
    [algorithm.washout]          # cueing.washout.WashoutConfig
    [algorithm.optimal]          # cueing.optimal.config.OptimalConfig (nested: mpc)
    [plant]                      # platform_model.config.PlantConfig
    [envelope]                   # scenarios.envelope.EnvelopeConfig
    [output]                     # record = true (write run.rrd)

The shipped library is ``scenarios/library/*.toml``; ``--set key.sub=value`` overrides any
entry on the command line.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from cueing.interface import CueingAlgorithm
from cueing.mpc.config import MpcConfig
from cueing.mpc.controller import MpcCueing
from cueing.mpc.solvers import BACKENDS, available_backends
from cueing.optimal.algorithm import OptimalCueing
from cueing.optimal.config import OptimalConfig
from cueing.washout import ClassicalWashout, WashoutConfig
from platform_model.config import PlantConfig
from platform_model.limits import ReferenceWorkspace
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
class MpcSpec:
    """The MPC cueing algorithm with its QP backend.

    Parameters
    ----------
    config : MpcConfig
        The controller's settings.
    backend : {"auto", "piqp", "daqp"}
        QP backend; ``auto`` takes DAQP (warm-started active set) when the ``daqp`` extra
        is installed, else PIQP (dense interior point, always installed).
    """

    config: MpcConfig = field(default_factory=MpcConfig)
    backend: Literal["auto", "piqp", "daqp"] = "auto"

    @property
    def backend_name(self) -> str:
        """The backend that will run."""
        if self.backend != "auto":
            return self.backend
        return "daqp" if "daqp" in available_backends() else "piqp"

    def build(self, workspace: ReferenceWorkspace, period_s: float) -> CueingAlgorithm:
        """The controller for this workspace."""
        if abs(self.config.control_period_s - period_s) > 1e-12:
            raise InputError(f"algorithm.mpc.control_period_s ({self.config.control_period_s}) differs from the plant's ({period_s})")
        try:
            solver = BACKENDS[self.backend_name]()
        except ImportError:
            raise InputError(f"QP backend '{self.backend_name}' is not installed", fix="pip install 'cuebench[daqp]', or set algorithm.backend = 'piqp'") from None
        return MpcCueing(self.config, workspace, solver)


@dataclass(frozen=True)
class WashoutSpec:
    """The classical washout baseline.

    Parameters
    ----------
    config : WashoutConfig
        Filter settings.
    """

    config: WashoutConfig = field(default_factory=WashoutConfig)

    def build(self, workspace: ReferenceWorkspace, period_s: float) -> CueingAlgorithm:
        """The filter algorithm (the workspace is not its concern: the envelope's is)."""
        return ClassicalWashout(self.config, period_s)


@dataclass(frozen=True)
class OptimalSpec:
    """The offline optimum of the MPC's problem (the whole target known in advance).

    Parameters
    ----------
    config : OptimalConfig
        The MPC whose problem is solved (``[algorithm.optimal.mpc]``) and the windowing.
    """

    config: OptimalConfig = field(default_factory=OptimalConfig)

    def build(self, workspace: ReferenceWorkspace, period_s: float) -> CueingAlgorithm:
        """The optimum for this workspace."""
        if abs(self.config.period_s - period_s) > 1e-12:
            raise InputError(
                f"algorithm.optimal.mpc.control_period_s ({self.config.period_s}) differs from the plant's ({period_s})"
            )
        return OptimalCueing(self.config, workspace)


ALGORITHMS: dict[str, type] = {"mpc": MpcSpec, "washout": WashoutSpec, "optimal": OptimalSpec}
"""Algorithm specifications by the name used in ``[algorithm] type``."""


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
    algorithm : MpcSpec, WashoutSpec or OptimalSpec
        The cueing algorithm.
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
    algorithm: Any = field(default_factory=MpcSpec)
    reference_point: Literal["eye", "pivot"] = "eye"
    plant: PlantConfig = field(default_factory=PlantConfig)
    envelope: EnvelopeConfig = field(default_factory=EnvelopeConfig)
    duration_s: float | None = None
    record: bool = True

    def summary(self) -> dict[str, Any]:
        """The scenario as plain data (for metrics.json and reports)."""
        algorithm_type = next((k for k, v in ALGORITHMS.items() if isinstance(self.algorithm, v)), type(self.algorithm).__name__)
        source_type = next((k for k, v in SOURCES.items() if isinstance(self.source, v)), type(self.source).__name__)
        data = to_dict(self)
        data["source"] = {"type": source_type, **to_dict(self.source)}
        data["algorithm"] = {"type": algorithm_type, **to_dict(self.algorithm)}
        if isinstance(self.algorithm, MpcSpec):
            data["algorithm"]["backend_used"] = self.algorithm.backend_name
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
    if kind not in ALGORITHMS:
        raise InputError(f"algorithm.type must be one of {', '.join(ALGORITHMS)}, got {kind!r}")
    reference_point = algorithm_table.pop("reference_point", "eye")
    if reference_point not in ("eye", "pivot"):
        raise InputError(f"algorithm.reference_point must be 'eye' or 'pivot', got {reference_point!r}")
    algorithm_table["config"] = algorithm_table.pop(kind, {})
    output = dict(data.get("output", {}))
    record = output.pop("record", True)
    if output or not isinstance(record, bool):
        raise InputError(f"[output] takes only record = true/false, got {data.get('output')!r}")
    kwargs: dict[str, Any] = {
        "name": str(data.get("name", "scenario")),
        "description": str(data.get("description", "")),
        "source": _typed(data["source"], SOURCES, "source"),
        "algorithm": from_dict(ALGORITHMS[kind], algorithm_table, "algorithm"),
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
    shipped = library()
    if name_or_path in shipped:
        path = shipped[name_or_path]
    elif Path(name_or_path).suffix == ".toml" or Path(name_or_path).exists():
        path = Path(name_or_path)
    else:
        raise InputError(f"no scenario '{name_or_path}'", fix=f"use a file, or one of: {', '.join(shipped)}")
    data = load_toml(path)
    if lap is not None:
        data["source"] = {"type": "lap", "path": lap, "format": lap_format or "csv"}
    elif lap_format is not None:
        raise InputError("--format needs --lap")
    data = apply_overrides(data, overrides or [])
    data.setdefault("name", path.stem)
    return scenario_from_dict(data, str(path))
