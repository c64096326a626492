import math

import numpy as np

from cueing.washout import WashoutConfig
from tools.washout_search import RANGES, draw, evaluate, search, table


def test_the_draws_are_seeded_and_inside_their_ranges():
    first, again = draw(np.random.default_rng(3)), draw(np.random.default_rng(3))
    assert first == again
    for key, (low, high, _) in RANGES.items():
        assert low <= first[key] <= high


def test_the_shipped_defaults_lie_inside_the_searched_ranges():
    config = WashoutConfig()
    for key, (low, high, _) in RANGES.items():
        channel, name = key.split(".")
        assert low <= getattr(getattr(config, channel), name) <= high, key


def test_a_short_search_ranks_real_closed_loop_runs():
    results = search(2, seed=1, duration_s=8.0)
    assert len(results) == 2
    for c in results:
        assert math.isfinite(c.correlation_f_x) and math.isfinite(c.correlation_f_y)
        assert c.peak_tilt_rate_deg_s > 0
    assert [not c.feasible for c in results] == sorted(not c.feasible for c in results)  # feasible first
    assert table(results).count("\n") == 3  # header, rule, two rows


def test_the_envelope_count_tells_a_washout_that_overruns_the_workspace_from_one_that_does_not():
    gentle = evaluate({"surge.gain": 0.05, "sway.gain": 0.05}, duration_s=8.0)
    harsh = evaluate({"surge.gain": 4.0, "surge.break_frequency_rad_s": 0.01, "surge.natural_frequency_rad_s": 0.3},
                     duration_s=8.0)
    assert gentle.envelope_interventions == 0 and gentle.feasible
    assert harsh.envelope_interventions > 0 and not harsh.feasible
