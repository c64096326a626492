import control as ct
import numpy as np
import pytest

from scenarios.outputs.freqresp import OMCT_FREQUENCIES_RAD_S, fit_phasor, response, settled_window


def test_omct_has_twelve_frequencies():
    assert len(OMCT_FREQUENCIES_RAD_S) == 12 and OMCT_FREQUENCIES_RAD_S[0] == 0.1 and OMCT_FREQUENCIES_RAD_S[-1] == 15.8


def test_fit_phasor_recovers_amplitude_and_phase_with_offset():
    t = np.arange(0.0, 20.0, 0.01)
    values = 0.7 * np.sin(2.0 * t + 0.4) + 3.0
    phasor = fit_phasor(t, values, 2.0)
    assert abs(phasor) == pytest.approx(0.7, rel=1e-9) and np.angle(phasor) == pytest.approx(0.4, abs=1e-9)


@pytest.mark.parametrize("omega", [0.251, 1.58, 6.31])
def test_fit_recovers_a_known_linear_system(omega):
    system = ct.tf([2.0, 1.0], [0.5, 1.2, 1.0])  # lead and a damped pair: gain and phase vary with w
    t = np.arange(0.0, 40.0 + 4 * 2 * np.pi / omega, 0.005)
    u = 0.3 * np.sin(omega * t)
    y = ct.forced_response(system, t, u).outputs
    window = settled_window(t, omega, 3)
    gain, phase = response(t[window], u[window], y[window], omega)
    expected = complex(ct.frequency_response(system, [omega]).complex.ravel()[0])
    assert gain == pytest.approx(abs(expected), rel=2e-3)
    assert phase == pytest.approx(np.degrees(np.angle(expected)), abs=0.3)
