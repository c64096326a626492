import json
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.apps.cli import main
from scenarios.outputs.trace import markdown

ROOT = Path(__file__).resolve().parents[3]


def test_trace_docs_are_generated_from_the_schema():
    assert (ROOT / "docs" / "trace.md").read_text() == markdown()


def test_run_writes_outputs_and_names_the_recording(tmp_path, capsys):
    code = main(["run", "braking", "--set", "duration_s=3", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    assert f"rerun {tmp_path / 'run.rrd'}" in out
    assert (tmp_path / "trace.parquet").exists() and (tmp_path / "run.rrd").exists()
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["finished"] and metrics["steps"] == 300


def test_list_names_the_shipped_scenarios(capsys):
    assert main(["list"]) == 0
    assert "sine-sweep" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, expected",
    [
        (["run", "no-such"], "no scenario 'no-such'"),
        (["run", "lap", "--set", "algorithm.mpc.previw=true"], "did you mean preview"),
        (["run", "--lap", "/no/such/file.csv"], "cannot read the file"),
    ],
)
def test_bad_input_exits_2_with_a_message_and_no_traceback(args, expected, tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "scenarios.apps.cli", *args, "--out", str(tmp_path)]
        if args[0] == "run"
        else [sys.executable, "-m", "scenarios.apps.cli", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert result.returncode == 2
    assert expected in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
