"""``cuebench tune``: the subcommand's arguments and what it does, in order.

Every check (scenarios, space, trial count, storage, Ray) runs before the first trial, so bad
input is one message and exit status 2 with nothing run. Then the study runs, and its
outputs are written from the finished trials, also when it is interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from rich.console import Console

from scenarios.algorithms import resolve, settings_key
from scenarios.apps.tune.objectives import OBJECTIVES
from scenarios.apps.tune.space import SearchSpace, apply, check_space, default_space, load_space
from scenarios.config_io import apply_overrides, load_toml
from scenarios.errors import InputError
from scenarios.scenario import Scenario, library

console = Console(stderr=True)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``tune`` with the command's subparsers."""
    p = sub.add_parser("tune", help="search an algorithm's tuning (Optuna, multi-objective, resumable)")
    p.add_argument("scenario", nargs="*", help="training scenarios: shipped names or TOML files (default: lap)")
    p.add_argument(
        "--lap", action="append", default=[], metavar="FILE", help="also train on this lap file (repeatable)"
    )
    p.add_argument(
        "--format", action="append", default=[], metavar="NAME", help="format of each --lap: csv, forza, tum, iac"
    )
    p.add_argument("--algorithm", default="mpc", help="mpc (default), washout, or package.module:Class (with --space)")
    p.add_argument("--space", help="search space TOML (default: the algorithm's shipped space)")
    p.add_argument("--trials", type=int, default=50, help="size of the study (running again adds the missing ones)")
    p.add_argument("--workers", type=int, help="trials at a time (default: the cores, or the Ray cluster's CPUs)")
    p.add_argument("--ray", metavar="auto|local|ADDRESS", help="run trials as Ray tasks (local: start Ray here)")
    p.add_argument("--storage", metavar="URL", help="Optuna storage URL (default: sqlite:///STUDY/study.db)")
    p.add_argument("--study", default="runs/tune", metavar="DIR", help="study folder (default runs/tune)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampler")
    p.add_argument(
        "--seed-from",
        metavar="DIR",
        help="start a new study with the Pareto front of this study folder's "
        "study.db (same space; e.g. a screening on shorter laps)",
    )
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override an entry of every scenario"
    )
    p.set_defaults(handler=main)


def _scenario_data(name_or_path: str, algorithm: str) -> tuple[str, dict[str, Any]]:
    shipped = library()
    if name_or_path in shipped:
        path = shipped[name_or_path]
    elif Path(name_or_path).exists():
        path = Path(name_or_path)
    else:
        raise InputError(f"no scenario '{name_or_path}'", fix=f"use a file, or one of: {', '.join(shipped)}")
    data = load_toml(path)
    data.setdefault("name", path.stem)
    table = dict(data.get("algorithm", {}))
    if table.get("type", "mpc") != algorithm:  # the searched algorithm replaces the scenario's own
        table = {k: v for k, v in table.items() if k in ("reference_point", settings_key(algorithm))}
    data["algorithm"] = {**table, "type": algorithm}
    return str(data["name"]), data


def training_set(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The training scenarios as parsed TOML (with ``--set``), by unique name."""
    resolve(args.algorithm)  # a registered name or package.module:Class, checked
    if args.format and len(args.format) not in (1, len(args.lap)):
        raise InputError("give one --format for all laps or one for each --lap")
    names = args.scenario or (["lap"] if not args.lap else [])
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        key, data = _scenario_data(name, args.algorithm)
        out[key] = apply_overrides(data, args.set)
    for i, lap in enumerate(args.lap):
        _, data = _scenario_data(names[0] if names else "lap", args.algorithm)
        fmt = args.format[min(i, len(args.format) - 1)] if args.format else "csv"
        data |= {"source": {"type": "lap", "path": lap, "format": fmt}, "name": Path(lap).stem}
        data.pop("duration_s", None)
        out[Path(lap).stem] = apply_overrides(data, args.set)
    if len(out) != len(names) + len(args.lap):
        raise InputError("two training scenarios have the same name", fix="rename one of the files")
    return out


def _built(scenarios: dict[str, dict[str, Any]]) -> dict[str, Scenario]:
    built = {name: apply(data, [], name) for name, data in scenarios.items()}
    for scenario in built.values():
        if hasattr(scenario.source, "read"):
            scenario.source.read()  # an unreadable lap file fails here, not in every trial
    return built


def _executor(args: argparse.Namespace):
    from scenarios.apps.tune.executors import LocalExecutor, RayExecutor

    if args.ray:
        return RayExecutor(args.ray, args.workers)
    return LocalExecutor(args.workers or os.cpu_count() or 1)


def main(args: argparse.Namespace) -> int:
    """Run ``cuebench tune`` (see :func:`add_parser`); 0 when a feasible tuning was found, else 3."""
    from scenarios.apps.tune.outputs import write_outputs
    from scenarios.apps.tune.study import open_storage, open_study, run_study

    if args.trials < 1:
        raise InputError(f"--trials must be at least 1, got {args.trials}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    scenarios = training_set(args)
    built = _built(scenarios)
    space: SearchSpace = load_space(args.space) if args.space else default_space(args.algorithm)
    check_space(space, scenarios)
    folder = Path(args.study)
    folder.mkdir(parents=True, exist_ok=True)
    url = args.storage or f"sqlite:///{(folder / 'study.db').resolve()}"
    setup = {"algorithm": args.algorithm, "scenarios": scenarios, "space": space.as_dict()}
    study = open_study(open_storage(url), setup, args.seed, args.workers or 1)
    screening = None
    if args.seed_from:
        import optuna

        from scenarios.apps.tune.study import STUDY_NAME

        db = Path(args.seed_from) / "study.db"
        if not db.is_file():
            raise InputError(f"--seed-from {args.seed_from}: no study.db there")
        screening = optuna.load_study(study_name=STUDY_NAME, storage=open_storage(f"sqlite:///{db.resolve()}"))
        if screening.user_attrs.get("setup", {}).get("space") != json.loads(json.dumps(setup["space"])):
            raise InputError(f"--seed-from {args.seed_from}: that study searched another space")
    executor = _executor(args)
    header = (
        f"Algorithm `{args.algorithm}` on {', '.join(f'`{n}`' for n in scenarios)}; space `{space.source}`; "
        f"storage `{url}`; sampler {type(study.sampler).__name__} (multi-objective, constrained), seed {args.seed}."
    )
    console.print(f"tuning {args.algorithm} on {len(scenarios)} scenarios, {executor.workers} workers; study {url}")
    start = time.perf_counter()

    def show(trial) -> None:
        if trial.values is None:
            console.print(f"trial {trial.number}: [red]failed[/red] {trial.user_attrs.get('error', '')}")
            return
        values = ", ".join(f"{n} {v:.3f}" for n, v in zip(OBJECTIVES, trial.values, strict=True))
        state = (
            "feasible"
            if trial.user_attrs["feasible"]
            else f"[yellow]infeasible[/yellow] ({trial.user_attrs['reason']})"
        )
        console.print(f"trial {trial.number}: {values}; {state}", soft_wrap=True)

    try:
        ran = run_study(study, args.trials, space, scenarios, built, executor, show, screening)
    finally:
        executor.close()
        exported = write_outputs(study.trials, space, scenarios, built, folder, header)
    wall = time.perf_counter() - start
    print(
        f"{ran} trials in {wall:.1f} s ({60 * ran / wall:.1f} a minute); "
        f"outputs in {folder}/ (report.md, trials.parquet, pareto.png)"
    )
    for item in exported:
        print(f"{item.label} (trial {item.trial}): cuebench run {item.path}")
    return 0 if exported else 3
