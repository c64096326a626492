from dataclasses import replace

import pytest

from scenarios.apps.run import run_scenario
from scenarios.apps.tune.objectives import ObjectiveConfig, score_lap
from scenarios.scenario import OutputSettings, load_scenario


@pytest.fixture(scope="module")
def braking(tmp_path_factory):
    scenario = replace(load_scenario("braking", ["duration_s=4"]), output=OutputSettings(record=False))
    return run_scenario(scenario, tmp_path_factory.mktemp("braking"))


def test_a_lap_is_scored_on_the_channels_it_asks_for(braking):
    score = score_lap(braking.trace_path, braking.metrics, ObjectiveConfig(), 0.01)
    assert set(score.channel_errors) == {"f_x"}  # straight braking: nothing to feel in f_y or w_z
    assert 0.0 < score.cue_error == score.channel_errors["f_x"] < 1.0
    assert score.finished and score.violations == score.interventions == score.hold_steps == 0
    assert score.tilt_over_s == braking.metrics.time_above_tilt_threshold_s


def test_a_lower_threshold_counts_at_least_as_many_wrong_sign_cues(braking):
    strict = score_lap(braking.trace_path, braking.metrics, ObjectiveConfig(force_threshold_m_s2=0.01), 0.01)
    loose = score_lap(braking.trace_path, braking.metrics, ObjectiveConfig(force_threshold_m_s2=1.0), 0.01)
    assert strict.wrong_sign_s >= loose.wrong_sign_s
    assert loose.wrong_sign_s == 0.0


def test_bad_objective_settings_are_refused():
    with pytest.raises(ValueError, match="channel_weights"):
        ObjectiveConfig(channel_weights=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="thresholds"):
        ObjectiveConfig(force_threshold_m_s2=0.0)
