import math

import numpy as np
import pytest
from PIL import Image

from scenarios.apps.compare import compare
from scenarios.outputs.report import metrics_rows


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    return compare("lap", ["mpc", "washout"], overrides=["output.record=false"], out_dir=out)


def test_both_algorithms_stay_inside_the_workspace_on_the_default_lap(comparison):
    for name in ("mpc", "washout"):
        metrics = comparison.results[name].metrics
        assert metrics.total_violations == 0, name
        assert sum(d.envelope_interventions for d in metrics.dofs.values()) == 0, name  # no clamping either


def test_mpc_tracks_better_than_the_washout_on_the_same_target(comparison):
    mpc, washout = comparison.results["mpc"].metrics, comparison.results["washout"].metrics
    for channel in ("f_x", "f_y"):
        assert mpc.channels[channel].correlation > washout.channels[channel].correlation
        assert mpc.channels[channel].rmse < washout.channels[channel].rmse


def test_report_has_a_finite_number_for_every_metric_and_the_figures(comparison):
    assert set(comparison.results) == {"mpc", "washout", "mpc-less-tilt"}
    for label, values in metrics_rows(comparison.results):
        assert len(values) == 3 and all(math.isfinite(v) for v in values), label
    text = comparison.path.read_text()
    assert "| metric | mpc | washout | mpc-less-tilt |" in text
    for figure in ("fig5_tracking.png", "fig6_frequency.png", "fig7_tunings.png"):
        assert f"]({figure})" in text
        image = Image.open(comparison.path.parent / figure)
        assert image.width > 400 and image.height > 200
        assert len(np.unique(np.asarray(image.convert("L")))) > 10  # not blank
    assert (comparison.path.parent / "compare.rrd").stat().st_size > 0


def test_the_less_tilt_tuning_tilts_less(comparison):
    base, less = comparison.results["mpc"].metrics, comparison.results["mpc-less-tilt"].metrics
    assert less.dofs["pitch"].position.peak_fraction < 0.8 * base.dofs["pitch"].position.peak_fraction
