"""The closed loop: vehicle source -> target -> cueing -> safety envelope -> MuJoCo plant.

Written out in :func:`run_scenario`, in the manner of dm_control's ``Environment.step``::

    state = plant.reset()
    algorithm.reset(feedback(state))
    for k in range(steps):
        reference = targets.reference(k, algorithm.preview_steps)
        command = algorithm.make_step(reference, feedback(state))   # reference-point pose
        pose, rate = reference_point.to_dof(command.pose, command.pose_rate)
        safe = envelope.filter(pose, rate, holding=command.status == HOLD)
        plant.command(safe.pose, safe.rate)
        record(k, reference, state, command, safe)                 # state at the step's start
        state = plant.step()                                        # 10 x 1 ms of physics

Row ``k`` of the trace holds the state measured at the start of step ``k`` (time
``k * T``), the reference of step ``k`` and the setpoint sent in it. Outputs go to one
folder: ``trace.parquet`` and ``run.rrd`` are written in chunks while the loop runs, and
``metrics.json`` at the end; if the run is interrupted (Ctrl-C, an exception), every
completed step is flushed and ``metrics.json`` says that the run did not finish.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cueing.interface import CueingAlgorithm, PlatformFeedback, StepStatus
from cueing.vestibular import CHANNELS, REST_STIMULUS, StreamingPerception, VestibularParameters
from platform_model.limits import DOF_NAMES
from platform_model.plant import PlantState, PlatformPlant
from platform_model.reference_point import ReferencePoint
from platform_model.rig import ACTUATORS, MOVING_BODIES
from scenarios.envelope import SafetyEnvelope
from scenarios.outputs.metrics import RunMetrics, metrics_from_trace
from scenarios.outputs.recording import RunRecording
from scenarios.scenario import Scenario
from scenarios.sources.lap import LapFile
from scenarios.sources.validation import check_motion
from scenarios.targets import TargetMotion
from scenarios.outputs.trace import COLUMNS, TraceWriter, group

_VEHICLE = group("vehicle_", CHANNELS)
_TARGET = group("target_", CHANNELS)
_TARGET_PERCEIVED = group("target_perceived_", CHANNELS)
_PLATFORM = group("platform_", CHANNELS)
_PLATFORM_PERCEIVED = group("platform_perceived_", CHANNELS)
_CMD = group("cmd_", DOF_NAMES)
_POS, _VEL, _ACC = group("pos_", DOF_NAMES), group("vel_", DOF_NAMES), group("acc_", DOF_NAMES)
_ACTUATOR_NAMES = tuple(a.removesuffix("_actuator") for a in ACTUATORS)
_ACT, _FORCE = group("act_", _ACTUATOR_NAMES), group("force_", _ACTUATOR_NAMES)
_ENVELOPE = group("envelope_", DOF_NAMES)
_SCALARS = {c.name: i for i, c in enumerate(COLUMNS)}


@dataclass(frozen=True)
class RunResult:
    """What a run produced.

    Parameters
    ----------
    out_dir : pathlib.Path
        The output folder.
    metrics : RunMetrics
        The metrics (also in ``metrics.json``).
    wall_time_s : float
        Wall time of the closed loop [s].
    simulated_s : float
        Simulated time covered [s].
    notes : tuple of str
        Importer repairs, warnings and faults.
    phase_time_s : dict of str to float
        Wall time spent in each phase of the loop over the whole run [s] (where the time
        goes): reference, algorithm, envelope (with the reference-point transforms), plant
        command, physics (10 x 1 ms and the state read), trace and recording.
    """

    out_dir: Path
    metrics: RunMetrics
    wall_time_s: float
    simulated_s: float
    notes: tuple[str, ...]
    phase_time_s: dict[str, float]

    @property
    def trace_path(self) -> Path:
        """The trace file."""
        return self.out_dir / "trace.parquet"

    @property
    def recording_path(self) -> Path:
        """The rerun recording (it exists only if the scenario records)."""
        return self.out_dir / "run.rrd"

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time [-]."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def _targets(scenario: Scenario, period_s: float, perception: VestibularParameters) -> tuple[TargetMotion, float | None, tuple[str, ...]]:
    """The target motion for the run, the time the source ends early (if it does), notes."""
    if isinstance(scenario.source, LapFile):
        imported = scenario.source.read()
        motion, notes = imported.motion, imported.notes
    else:
        motion, notes = scenario.source.motion(), ()
    check_motion(motion.time_s, motion.specific_force, motion.angular_velocity, motion.name or type(scenario.source).__name__)
    targets = TargetMotion.build(motion, period_s, scenario.scaling, perception)
    duration = scenario.duration_s
    if duration is None:
        return targets, None, notes
    steps = int(round(duration / period_s))
    if steps <= len(targets):
        return TargetMotion(targets.time_s[:steps], targets.vehicle[:steps], targets.target[:steps], targets.perceived[:steps]), None, notes
    # the source stops before the run does: rest from there on, and the envelope parks the rig
    extra = steps - len(targets)
    rest = np.tile(REST_STIMULUS, (extra, 1))
    last = targets.perceived[-1:]
    padded = TargetMotion(
        np.arange(steps) * period_s,
        np.vstack([targets.vehicle, rest]),
        np.vstack([targets.target, rest]),
        np.vstack([targets.perceived, np.repeat(last, extra, axis=0)]),
    )
    return padded, len(targets) * period_s, notes


def _feedback(reference_point: ReferencePoint, state: PlantState) -> PlatformFeedback:
    return PlatformFeedback(*reference_point.from_dof(state.pose, state.velocity))


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    algorithm: CueingAlgorithm | None = None,
    progress: Callable[[int, int], None] | None = None,
    chunk_rows: int = 1000,
) -> RunResult:
    """Run a scenario closed loop and write its outputs.

    Parameters
    ----------
    scenario : Scenario
        What to run.
    out_dir : str or pathlib.Path
        Output folder (created).
    algorithm : CueingAlgorithm, optional
        Use this algorithm object instead of building the scenario's (for custom or
        instrumented algorithms; it must plan in the scenario's reference point).
    progress : callable, optional
        Called as ``progress(step, steps)`` every chunk.
    chunk_rows : int
        Steps per trace and recording chunk (the flush interval).

    Returns
    -------
    RunResult
        Paths, metrics and timing.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plant = PlatformPlant(scenario.plant)
    period = plant.config.control_period_s
    perception = VestibularParameters()
    targets, source_end_s, notes = _targets(scenario, period, perception)
    offset = plant.design.geometry.eye if scenario.reference_point == "eye" else np.zeros(3)
    reference_point = ReferencePoint(offset)
    # the algorithm plans inside what the envelope lets through
    workspace = reference_point.workspace(scenario.envelope.limits(plant.limits), scenario.envelope.strokes(plant.design.stroke_limit()))
    if algorithm is None:
        algorithm = scenario.algorithm.build(workspace, period)
    envelope = SafetyEnvelope(scenario.envelope, plant.limits, plant.workspace, period)
    platform_perception = StreamingPerception(period, perception)
    steps = len(targets)

    bodies = np.empty((chunk_rows, len(MOVING_BODIES), 7))
    legs = np.empty((chunk_rows, 3, 2, 3))
    recording = None
    if scenario.record:
        ranges = plant.model.actuator_ctrlrange[[plant.model.actuator(a).id for a in ACTUATORS]]
        recording = RunRecording(out / "run.rrd", plant.model, plant.limits, ranges, scenario.name)

    def finish_chunk(rows: np.ndarray) -> None:
        rows[:, _PLATFORM_PERCEIVED] = platform_perception.process(rows[:, _PLATFORM])
        if recording is not None:
            recording.write(rows, bodies[: len(rows)], legs[: len(rows)])

    trace = TraceWriter(out / "trace.parquet", {"scenario": json.dumps(scenario.summary())}, chunk_rows, finish_chunk)
    holding = StepStatus.HOLD
    state = plant.reset()
    algorithm.reset(_feedback(reference_point, state))
    envelope.reset(state.pose)
    finished, reason, error = False, None, None
    phases = dict.fromkeys(("reference", "algorithm", "envelope", "plant command", "physics", "trace and recording"), 0.0)
    clock = time.perf_counter
    start = clock()
    k = 0
    try:
        for k in range(steps):
            t0 = clock()
            if source_end_s is not None and k * period >= source_end_s:
                envelope.trip(f"the vehicle source stopped at {source_end_s:.2f} s")
            reference = targets.reference(k, algorithm.preview_steps)
            t1 = clock()
            command = algorithm.make_step(reference, _feedback(reference_point, state))
            t2 = clock()
            pose, rate = reference_point.to_dof(command.pose, command.pose_rate)
            safe = envelope.filter(pose, rate, holding=command.status == holding)
            t3 = clock()
            plant.command(safe.pose, safe.rate)
            t4 = clock()

            row = trace.row()
            i = k % chunk_rows
            row[_SCALARS["time_s"]] = k * period
            row[_VEHICLE] = targets.vehicle[k]
            row[_TARGET] = reference.stimulus
            row[_TARGET_PERCEIVED] = reference.perceived
            row[_PLATFORM[:3]] = state.eye_specific_force
            row[_PLATFORM[3:]] = state.eye_angular_velocity
            row[_CMD] = safe.pose
            row[_POS], row[_VEL], row[_ACC] = state.pose, state.velocity, state.acceleration
            row[_ACT], row[_FORCE] = state.actuator_position, state.actuator_force
            row[_SCALARS["solve_time_s"]] = command.solve_time_s
            row[_SCALARS["solver_status"]] = int(command.status)
            row[_SCALARS["solver_iterations"]] = command.iterations
            row[_ENVELOPE] = safe.intervened
            row[_SCALARS["envelope_stroke_limited"]] = safe.stroke_limited
            row[_SCALARS["envelope_fault"]] = safe.fault is not None
            if recording is not None:
                position, quaternion = plant.body_frames()
                bodies[i, :, :3], bodies[i, :, 3:] = position, quaternion
                legs[i] = plant.jack_legs()
            t5 = clock()
            state = plant.step()
            t6 = clock()
            if trace.commit() is not None and progress is not None:
                progress(k + 1, steps)
            t7 = clock()
            phases["reference"] += t1 - t0
            phases["algorithm"] += t2 - t1
            phases["envelope"] += t3 - t2
            phases["plant command"] += t4 - t3
            phases["physics"] += t6 - t5
            phases["trace and recording"] += (t5 - t4) + (t7 - t6)
        finished = True
    except BaseException as exc:  # noqa: BLE001 - outputs must survive Ctrl-C or any error; re-raised below
        error = exc
        what = "interrupted by the user" if isinstance(exc, KeyboardInterrupt) else f"stopped by an error ({exc!r})"
        reason = f"{what} at step {k} ({k * period:.2f} s)"
    finally:
        wall = time.perf_counter() - start
        trace.close()
        if recording is not None:
            recording.close()
    if progress is not None:
        progress(trace.rows_written, steps)
    run_notes = tuple(notes) + ((f"safety envelope: {envelope.fault}",) if envelope.fault else ()) + ((reason,) if reason else ())
    metrics = metrics_from_trace(
        out / "trace.parquet",
        plant.limits,
        period,
        finished=finished,
        fault=envelope.fault,
        notes=run_notes,
        scenario=scenario.summary(),
    )
    timing = {"wall_time_s": wall, "phase_time_s": phases}  # for RunResult read back (cuebench compare RUN_DIR ...)
    (out / "metrics.json").write_text(json.dumps({**asdict(metrics), **timing}, indent=2), encoding="utf-8")
    if error is not None:
        raise error
    return RunResult(out, metrics, wall, trace.rows_written * period, run_notes, phases)
