"""The ``cuebench`` command: run scenarios, list them, compare algorithms, benchmark.

Errors in the input (files, scenario keys) are printed as one clear message and exit with
status 2; other failures exit with status 1. A traceback is shown only with ``--debug``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from scenarios.errors import CuebenchError
from scenarios.apps.run import RunResult, run_scenario
from scenarios.scenario import library, load_scenario

console = Console(stderr=True)


def _progress_bar(description: str) -> Progress:
    return Progress(TextColumn(description), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn(), console=console, transient=True)


def run_with_progress(scenario, out_dir: Path, description: str) -> RunResult:
    """Run a scenario, showing a progress bar when it takes more than a moment."""
    with _progress_bar(description) as bar:
        task = bar.add_task(description, total=None)

        def progress(step: int, steps: int) -> None:
            bar.update(task, completed=step, total=steps)

        return run_scenario(scenario, out_dir, progress=progress)


def summary_table(results: dict[str, RunResult]) -> Table:
    """Per-channel tracking and workspace use, one column per run."""
    table = Table(title="cue tracking (perceived, platform vs target) and workspace use")
    table.add_column("metric")
    for name in results:
        table.add_column(name, justify="right")
    first = next(iter(results.values())).metrics
    for channel in first.channels:
        table.add_row(f"{channel} correlation", *[f"{r.metrics.channels[channel].correlation:.3f}" for r in results.values()])
    for channel in first.channels:
        table.add_row(f"{channel} RMSE", *[f"{r.metrics.channels[channel].rmse:.3f}" for r in results.values()])
    for dof in first.dofs:
        table.add_row(f"{dof} peak position use", *[f"{r.metrics.dofs[dof].position.peak_fraction:.0%}" for r in results.values()])
    table.add_row("workspace violations (plant)", *[str(r.metrics.total_violations) for r in results.values()])
    table.add_row("envelope interventions", *[str(sum(d.envelope_interventions for d in r.metrics.dofs.values())) for r in results.values()])
    table.add_row(escape("peak tilt rate [deg/s]"), *[f"{r.metrics.peak_tilt_rate_deg_s:.2f}" for r in results.values()])
    table.add_row(escape("solve time median / p99 [ms]"), *[f"{1e3 * r.metrics.solver.median_s:.3f} / {1e3 * r.metrics.solver.p99_s:.3f}" for r in results.values()])
    table.add_row("real-time factor", *[f"{r.real_time_factor:.1f}x" for r in results.values()])
    return table


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, args.set, args.lap, args.format)
    if args.no_record:
        from dataclasses import replace

        scenario = replace(scenario, record=False)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    result = run_with_progress(scenario, out, f"running {scenario.name}")
    for note in result.notes:
        console.print(f"[yellow]note:[/yellow] {note}")
    Console().print(summary_table({scenario.name: result}))
    print(f"outputs in {out}/ (trace.parquet, metrics.json{', run.rrd' if scenario.record else ''})")
    if scenario.record:
        print(f"open the recording with:  rerun {out / 'run.rrd'}")
    return 0 if result.metrics.total_violations == 0 else 3


def _cmd_list(args: argparse.Namespace) -> int:
    table = Table(title="shipped scenarios")
    table.add_column("name")
    table.add_column("description")
    for name in library():
        table.add_row(name, load_scenario(name).description)
    Console().print(table)
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from scenarios.apps.compare import compare

    report = compare(args.scenario, args.algorithms.split(","), args.variant, args.set, Path(args.out), args.lap, args.format, run=run_with_progress)
    Console().print(summary_table(report.results))
    print(f"report: {report.path}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from scenarios.apps.bench import main as bench_main

    return bench_main(args)


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(prog="cuebench", description="Virtual motion-platform testbench for motion cueing.")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks")
    sub = parser.add_subparsers(dest="command", required=True)

    def scenario_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("scenario", nargs="?", default="lap", help="a shipped scenario name (cuebench list) or a TOML file; default: lap")
        p.add_argument("--lap", help="replay this lap file instead of the scenario's source")
        p.add_argument("--format", help="format of --lap: csv (default), forza, tum, iac")
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario entry, e.g. algorithm.mpc.preview=true")

    run = sub.add_parser("run", help="run a scenario closed loop")
    scenario_args(run)
    run.add_argument("--out", help="output folder (default runs/<name>)")
    run.add_argument("--no-record", action="store_true", help="do not write the rerun recording")
    run.set_defaults(handler=_cmd_run)

    lst = sub.add_parser("list", help="list the shipped scenarios")
    lst.set_defaults(handler=_cmd_list)

    cmp_ = sub.add_parser("compare", help="run algorithms or tunings side by side and write a report")
    scenario_args(cmp_)
    cmp_.add_argument("--algorithms", default="mpc,washout", help="comma-separated: mpc, washout (default both)")
    cmp_.add_argument("--variant", action="append", default=[], metavar="NAME:KEY=VALUE[,KEY=VALUE]", help="an extra run with overrides, e.g. 'calm:algorithm.mpc.weights.input_rate=[0.3,0.45,0.05,170,400,5]'")
    cmp_.add_argument("--out", default="runs/compare", help="output folder (default runs/compare)")
    cmp_.set_defaults(handler=_cmd_compare)

    bench = sub.add_parser("bench", help="measure the speed of the cueing loop and the QP backends")
    bench.add_argument("--json", help="also write the results to this JSON file")
    bench.add_argument("--dump-qp", metavar="FILE.npz", help="write the QPs of a default-lap run for other solvers")
    bench.add_argument("--quick", action="store_true", help="shorter runs (a smoke test, not a measurement)")
    bench.set_defaults(handler=_cmd_bench)

    from scenarios.apps.tune.command import add_parser as add_tune

    add_tune(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cuebench`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except CuebenchError as exc:
        if args.debug:
            raise
        console.print(f"[red]error:[/red] {exc}")
        return 2
    except KeyboardInterrupt as exc:
        if args.debug:
            raise
        detail = f": {escape(str(exc))}" if str(exc) else ""
        console.print(f"[yellow]interrupted[/yellow]{detail}; completed steps are kept in the output folder")
        return 130
    except Exception as exc:  # noqa: BLE001 - the user gets a message, not a traceback
        if args.debug:
            raise
        console.print(f"[red]error:[/red] {type(exc).__name__}: {exc}\n(run with --debug for the traceback)")
        return 1


if __name__ == "__main__":
    sys.exit(main())
