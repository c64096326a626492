"""Scenarios: what to replay, how to cue it, on which platform - from TOML files.

A scenario file has these tables (all optional but ``[source]``)::

    name = "lap"
    description = "..."
    duration_s = 60.0            # cut the source (optional)

    [source]                     # type = lap | step | ramp | sine | chirp | braking | slalom | double_lane_change
    type = "lap"                 # the other keys are the source's fields
    path = ""                    # lap: empty = the embedded default lap

    [scaling]                    # scenarios.targets.CueScaling
    [algorithm]                  # type = mpc (MpcSpec: backend, reference_point) | washout | optimal
    [algorithm.mpc]              # cueing.mpc.config.MpcConfig (nested: weights, vestibular)
    [algorithm.washout]          # cueing.washout.WashoutConfig (with type = washout)
    [algorithm.optimal]          # cueing.optimal.config.OptimalConfig (with type = optimal; nested: mpc)
    [plant]                      # platform_model.config.PlantConfig
    [envelope]                   # platform_model.envelope.EnvelopeConfig
    [output]                     # OutputSettings: record = true (write run.rrd)

Each table is the dataclass named beside it, key for key (:func:`scenarios.config_io.from_dict`
loads it; :meth:`Scenario.summary` writes the same layout back).

The shipped library is ``scenarios/library/*.toml``; ``--set key.sub=value`` overrides any
entry on the command line.
"""

from __future__ import annotations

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
from platform_model.envelope import EnvelopeConfig
from platform_model.limits import ReferenceWorkspace
from platform_model.checks import require_positive
from scenarios.config_io import apply_overrides, from_dict, load_toml, to_dict, typed_field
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
    """The MPC cueing algorithm with its QP backend (``[algorithm] type = "mpc"``).

    Parameters
    ----------
    mpc : MpcConfig
        The controller's settings (``[algorithm.mpc]``).
    backend : {"auto", "piqp", "daqp"}
        QP backend; ``auto`` takes DAQP (warm-started active set) when the ``daqp`` extra
        is installed, else PIQP (dense interior point, always installed).
    reference_point : {"eye", "pivot"}
        The point whose motion the algorithm plans: the driver's eye (default) or the
        pivot of the tilt column.
    """

    mpc: MpcConfig = field(default_factory=MpcConfig)
    backend: Literal["auto", "piqp", "daqp"] = "auto"
    reference_point: Literal["eye", "pivot"] = field(default="eye", kw_only=True)

    @property
    def config(self) -> MpcConfig:
        """The algorithm's configuration (every specification has one)."""
        return self.mpc

    @property
    def backend_name(self) -> str:
        """The backend that will run."""
        if self.backend != "auto":
            return self.backend
        return "daqp" if "daqp" in available_backends() else "piqp"

    def build(self, workspace: ReferenceWorkspace, control_period_s: float) -> CueingAlgorithm:
        """The controller for this workspace."""
        if abs(self.mpc.control_period_s - control_period_s) > 1e-12:
            problem = f"algorithm.mpc.control_period_s ({self.mpc.control_period_s}) differs from the plant's ({control_period_s})"
            raise InputError(problem)
        try:
            solver = BACKENDS[self.backend_name]()
        except ImportError:
            fix = "pip install 'cuebench[daqp]', or set algorithm.backend = 'piqp'"
            raise InputError(f"QP backend '{self.backend_name}' is not installed", fix=fix) from None
        return MpcCueing(self.mpc, workspace, solver)


@dataclass(frozen=True)
class WashoutSpec:
    """The classical washout baseline (``[algorithm] type = "washout"``).

    Parameters
    ----------
    washout : WashoutConfig
        Filter settings (``[algorithm.washout]``).
    reference_point : {"eye", "pivot"}
        The point whose motion the algorithm plans (as for :class:`MpcSpec`).
    """

    washout: WashoutConfig = field(default_factory=WashoutConfig)
    reference_point: Literal["eye", "pivot"] = field(default="eye", kw_only=True)

    @property
    def config(self) -> WashoutConfig:
        """The algorithm's configuration (every specification has one)."""
        return self.washout

    def build(self, workspace: ReferenceWorkspace, control_period_s: float) -> CueingAlgorithm:
        """The filter algorithm (the workspace is not its concern: the envelope's is)."""
        return ClassicalWashout(self.washout, control_period_s)


@dataclass(frozen=True)
class OptimalSpec:
    """The offline optimum of the MPC's problem, the whole target known (``[algorithm] type = "optimal"``).

    Parameters
    ----------
    optimal : OptimalConfig
        The MPC whose problem is solved (``[algorithm.optimal.mpc]``) and the windowing
        (``[algorithm.optimal]``).
    reference_point : {"eye", "pivot"}
        The point whose motion the algorithm plans (as for :class:`MpcSpec`).
    """

    optimal: OptimalConfig = field(default_factory=OptimalConfig)
    reference_point: Literal["eye", "pivot"] = field(default="eye", kw_only=True)

    @classmethod
    def of(cls, spec: MpcSpec) -> "OptimalSpec":
        """The optimum of an MPC specification: its model, weights and limits, its reference point."""
        return cls(OptimalConfig(mpc=spec.mpc), reference_point=spec.reference_point)

    @property
    def config(self) -> OptimalConfig:
        """The algorithm's configuration (every specification has one)."""
        return self.optimal

    def build(self, workspace: ReferenceWorkspace, control_period_s: float) -> CueingAlgorithm:
        """The optimum for this workspace."""
        if abs(self.optimal.control_period_s - control_period_s) > 1e-12:
            period = self.optimal.control_period_s
            raise InputError(f"algorithm.optimal.mpc.control_period_s ({period}) differs from the plant's "
                             f"({control_period_s})")
        return OptimalCueing(self.optimal, workspace)


ALGORITHMS: dict[str, type] = {"mpc": MpcSpec, "washout": WashoutSpec, "optimal": OptimalSpec}
"""Algorithm specifications by the name used in ``[algorithm] type``."""


@dataclass(frozen=True)
class OutputSettings:
    """What a run writes besides ``trace.parquet`` and ``metrics.json`` (``[output]``).

    Parameters
    ----------
    record : bool
        Write the rerun recording ``run.rrd``.
    """

    record: bool = True


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario: the dataclass of a scenario file, table for table.

    Parameters
    ----------
    name : str
        Short name (also the default output folder).
    description : str
        One line on what it shows.
    source : LapFile or a synthetic source
        The vehicle motion (``[source]``, its class named by ``type``: :data:`SOURCES`).
    scaling : CueScaling
        Vehicle-to-target scaling (``[scaling]``).
    algorithm : MpcSpec, WashoutSpec or OptimalSpec
        The cueing algorithm (``[algorithm]``, its class named by ``type``: :data:`ALGORITHMS`;
        ``mpc`` when not given).
    plant : PlantConfig
        The platform plant (``[plant]``).
    envelope : EnvelopeConfig
        The safety envelope (``[envelope]``).
    duration_s : float or None
        Cut the source to this length, or pad it with rest (the envelope then parks the
        platform) [s].
    output : OutputSettings
        What the run writes (``[output]``).
    """

    name: str
    description: str
    source: Any = typed_field(SOURCES)
    scaling: CueScaling = field(default_factory=CueScaling)
    algorithm: Any = typed_field(ALGORITHMS, default_factory=MpcSpec)
    plant: PlantConfig = field(default_factory=PlantConfig)
    envelope: EnvelopeConfig = field(default_factory=EnvelopeConfig)
    duration_s: float | None = None
    output: OutputSettings = field(default_factory=OutputSettings)

    def __post_init__(self) -> None:
        if self.duration_s is not None:
            require_positive(self, "duration_s")

    @property
    def record(self) -> bool:
        """Whether the run writes the rerun recording (``output.record``)."""
        return self.output.record

    def summary(self) -> dict[str, Any]:
        """The scenario as plain data in the TOML layout (for metrics.json and reports), with
        the QP backend that runs."""
        data = to_dict(self)
        if isinstance(self.algorithm, MpcSpec):
            data["algorithm"]["backend_used"] = self.algorithm.backend_name
        return data


def scenario_from_dict(data: dict[str, Any], where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (the layout of the module docstring)."""
    return from_dict(Scenario, {"name": "scenario", "description": "", **data}, where)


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
