from tools.bench_tune import measure


def test_the_tune_benchmark_measures_a_rate_and_the_workers_memory():
    rate, memory = measure(workers=1, trials=2, duration_s=1.0)
    assert rate > 0
    assert 50 < memory < 4000  # a worker holds MuJoCo, the QP and the trace: tens to hundreds of MiB
