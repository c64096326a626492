"""The soak tool on a short loop: memory must not grow with the run length."""

import math

import pytest

from tools.soak import GROWTH_BOUND_MB, rss_mb, soak


@pytest.mark.skipif(math.isnan(rss_mb()), reason="needs /proc/self/status (Linux)")
def test_three_laps_run_clean_with_flat_memory(tmp_path):
    result = soak(laps=3, out_dir=tmp_path, chunk_rows=500)
    assert result.violations == 0
    assert result.simulated_s == pytest.approx(3 * result.first_lap_steps * 0.01, abs=0.05)
    assert len(result.rss_mb) > 40
    # flat: after the first lap, growth within the bound, and no steady climb lap over lap
    assert result.growth_mb <= GROWTH_BOUND_MB
    laps = [
        result.rss_mb[
            (result.steps >= k * result.first_lap_steps) & (result.steps < (k + 1) * result.first_lap_steps)
        ].max()
        for k in (1, 2)
    ]
    assert laps[1] - laps[0] <= GROWTH_BOUND_MB / 2
