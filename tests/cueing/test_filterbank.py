import numpy as np
import pytest
from scipy import signal

from cueing.filterbank import FilterBank


def test_single_samples_and_chunks_give_one_lfilter_over_the_whole_signal():
    rng = np.random.default_rng(7)
    filters = [signal.butter(2, 0.2), signal.butter(4, 0.1), ([0.5, 0.5], [1.0]), ([2.0, -1.0, 0.3], [2.0, -0.5])]
    x = rng.normal(size=(300, 4)) + 3.0
    bank = FilterBank(filters)
    with pytest.raises(RuntimeError):
        bank.step(x[0])
    bank.start(x[0])
    assert bank.started
    out = np.vstack([bank.process(x[:100]), [bank.step(v) for v in x[100:150]], bank.process(x[150:])])
    for i, (b, a) in enumerate(filters):
        zi = signal.lfilter_zi(b, a) * x[0, i] if max(len(b), len(a)) > 1 else None
        expected = signal.lfilter(b, a, x[:, i], zi=zi)[0] if zi is not None else signal.lfilter(b, a, x[:, i])
        np.testing.assert_allclose(out[:, i], expected, rtol=1e-10, atol=1e-10)


def test_streaming_perception_one_step_at_a_time_is_the_offline_perception():
    from cueing.vestibular import REST_STIMULUS, StreamingPerception, perceive

    rng = np.random.default_rng(11)
    stimulus = REST_STIMULUS + 0.3 * np.cumsum(rng.normal(size=(500, 6)), axis=0) * 0.05
    streaming = StreamingPerception(0.01)
    steps = np.array([streaming.step(s) for s in stimulus[:200]])
    rest = streaming.process(stimulus[200:])
    np.testing.assert_allclose(np.vstack([steps, rest]), perceive(stimulus, 0.01), rtol=1e-9, atol=1e-12)
