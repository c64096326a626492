import subprocess
import sys

import control as ct
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cueing.perception_model import PERCEIVED, build_perception_model
from cueing.vestibular import (
    GRAVITY,
    REST_STIMULUS,
    CanalParameters,
    OtolithParameters,
    VestibularParameters,
    perceive,
    sample_left_limit,
    vestibular_system,
)

PERIOD = 0.01


def analytic_canal(w, p=CanalParameters()):
    s = 1j * w
    return p.k * s**2 / ((1 + p.t1_s * s) * (1 + p.t2_s * s))


def analytic_otolith(w, p=OtolithParameters()):
    s = 1j * w
    return p.gain * (1 + p.t1_s * s) / ((1 + p.t2_s * s) * (1 + p.t3_s * s))


@pytest.mark.parametrize("freq_hz", [0.005, 0.05, 0.3, 1.0, 3.0])
def test_continuous_model_matches_the_analytic_transfer_functions(freq_hz):
    system = vestibular_system(VestibularParameters())
    w = 2 * np.pi * freq_hz
    response = system(1j * w)  # (outputs, inputs)
    for i in range(3):
        assert response[i, i] == pytest.approx(analytic_otolith(w), rel=1e-9)
        assert response[3 + i, 3 + i] == pytest.approx(analytic_canal(w), rel=1e-9)
    off_diagonal = response - np.diag(np.diag(response))
    assert np.abs(off_diagonal).max() < 1e-12


@pytest.mark.parametrize("freq_hz", [0.01, 0.1, 0.5, 1.0])
def test_sampled_model_matches_continuous_at_low_frequency(freq_hz):
    a, b, c, d = sample_left_limit(vestibular_system(VestibularParameters()), PERIOD)
    w = 2 * np.pi * freq_hz
    z = np.exp(1j * w * PERIOD)
    # left-limit sampling: y(k) = C x(k) + D u(k-1), so the feedthrough carries z^-1
    discrete = c @ np.linalg.solve(z * np.eye(a.shape[0]) - a, b) + d / z
    # The hold delays by half a sample on average; the canals' direct part is also read at
    # the end of the hold interval (left limit), so they lag by one whole sample.
    half_sample, one_sample = np.exp(-0.5j * w * PERIOD), np.exp(-1j * w * PERIOD)
    for i in range(3):
        assert abs(discrete[i, i] - analytic_otolith(w) * half_sample) <= 0.005 * abs(analytic_otolith(w))
        assert abs(discrete[3 + i, 3 + i] - analytic_canal(w) * one_sample) <= 0.005 * abs(analytic_canal(w))


def test_perceive_step_response_is_the_continuous_one_sampled():
    n = 3000
    stimulus = np.tile(REST_STIMULUS, (n, 1))
    stimulus[100:, 0] += 1.0
    stimulus[100:, 5] += 0.2
    out = perceive(stimulus, PERIOD)
    t = (np.arange(n) - 100) * PERIOD
    oto = ct.step_response(OtolithParameters().transfer_function(), T=t[100:]).outputs
    can = ct.step_response(CanalParameters().transfer_function(), T=t[100:]).outputs
    assert np.all(out[:101] == 0.0)  # rest is perceived as nothing; the step shows one sample later
    np.testing.assert_allclose(out[101:, 0], oto[1:], atol=1e-6)
    np.testing.assert_allclose(out[101:, 5], 0.2 * can[1:], atol=1e-6)


def test_otolith_steady_state_is_its_gain_and_canals_wash_out():
    n = 60000  # 600 s
    stimulus = np.tile(REST_STIMULUS, (n, 1))
    stimulus[:, 1] += 2.0
    stimulus[:, 3] += 0.1
    out = perceive(stimulus, PERIOD)  # starts in the steady state of the first sample
    assert out[-1, 1] == pytest.approx(0.4 * 2.0, rel=1e-6)
    assert abs(out[-1, 3]) < 1e-9


@pytest.mark.parametrize("theta_deg", [-8.0, 5.0])
def test_static_tilt_is_indistinguishable_from_acceleration(theta_deg):
    """Perceived f_x at DC equals K_OTH g sin(theta) toward the tilt (nose-up gives +f_x)."""
    theta = np.radians(theta_deg)
    n = 10
    # the specific force in the cockpit frame of a cockpit pitched by theta at rest: R^T (0, 0, g),
    # from the rotation itself (ISO 8855: positive pitch, nose down, turns +x towards -z)
    rotation = Rotation.from_euler("ZYX", [0.0, theta, 0.0])
    tilted = np.tile(np.concatenate([rotation.inv().apply([0.0, 0.0, GRAVITY]), np.zeros(3)]), (n, 1))
    k_oth = OtolithParameters().gain
    assert perceive(tilted, PERIOD)[-1, 0] == pytest.approx(-k_oth * GRAVITY * np.sin(theta))
    # a level cockpit accelerating forward at -g sin(theta) is felt the same on x
    accelerating = np.tile([-GRAVITY * np.sin(theta), 0.0, GRAVITY, 0, 0, 0], (n, 1))
    assert perceive(tilted, PERIOD)[-1, 0] == pytest.approx(perceive(accelerating, PERIOD)[-1, 0])
    # the complete platform model: a held pitch angle alone, at DC
    model = build_perception_model(control_period_s=PERIOD)
    x = np.zeros(model.n_states)
    x[model.kinematic_index[7]] = theta  # pitch
    for _ in range(20000):
        x = model.a @ x
    y = model.c @ x
    assert y[PERCEIVED][0] == pytest.approx(-k_oth * GRAVITY * theta, rel=1e-6)
    if theta < 0:
        assert y[PERCEIVED][0] > 0  # nose-up feels like accelerating forward


def test_parameters_are_per_axis():
    params = VestibularParameters(otolith_y=OtolithParameters(gain=0.8))
    n = 60000
    stimulus = np.tile(REST_STIMULUS, (n, 1))
    stimulus[:, 0] += 1.0
    stimulus[:, 1] += 1.0
    out = perceive(stimulus, PERIOD, params)
    assert out[-1, 0] == pytest.approx(0.4)
    assert out[-1, 1] == pytest.approx(0.8)


def test_invalid_parameters_are_rejected():
    with pytest.raises(ValueError):
        CanalParameters(t1_s=0.0)
    with pytest.raises(ValueError):
        OtolithParameters(t3_s=-1.0)
    with pytest.raises(ValueError):
        perceive(np.zeros((10, 5)), PERIOD)


def test_cueing_never_imports_mujoco():
    code = "import sys, cueing, cueing.mpc.controller, cueing.vestibular; sys.exit('mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_streaming_perception_equals_perceiving_the_whole_series():
    from cueing.vestibular import StreamingPerception

    rng = np.random.default_rng(3)
    stimulus = REST_STIMULUS + rng.normal(size=(1000, 6))
    streaming = StreamingPerception(PERIOD)
    chunks = [streaming.process(part) for part in np.array_split(stimulus, 7)]
    np.testing.assert_allclose(np.vstack(chunks), perceive(stimulus, PERIOD), atol=1e-12)
