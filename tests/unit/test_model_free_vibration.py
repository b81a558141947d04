"""Free vibration at rest (mu = 0, pivot sliding): the nonlinear model rings at the linear model's modes.

The hammer strikes the rotor at rest; the decay of the CM X displacement is fitted with the matrix-pencil
method (exact for a noise-free sum of damped sinusoids) and its poles compared with the eigenvalues of the
linearised sliding model.  Tolerance 0.2 % on frequency and damping ratio.
"""

import numpy as np

from mb_sim.linear import modal
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation


def matrix_pencil_poles(signal, sample_rate_hz, order):
    """Continuous-time poles of ``order`` damped exponentials fitted to ``signal`` (matrix pencil, SVD-truncated)."""
    n = len(signal)
    rows = n // 2
    hankel = np.array([signal[i:i + rows + 1] for i in range(n - rows)])
    _, _, vh = np.linalg.svd(hankel, full_matrices=False)
    v = vh[:order].T
    pencil = np.linalg.pinv(v[:-1]) @ v[1:]
    return np.log(np.linalg.eigvals(pencil).astype(complex)) * sample_rate_hz


def test_free_decay_matches_linear_sliding_modes():
    params = resolve_params(overrides={"mu": 0.0})
    sim = RotorSimulation(params, start="rest")
    sim.fire_hammer(impulse_ns=1e-4, duration_s=1e-3, z_body_m=params["h_laser"], direction=(1.0, 0.0))
    rate = 500.0
    sim.advance(2, rate)  # let the pulse end
    block = sim.advance(600, rate)
    poles = matrix_pencil_poles(block["cm_x"], rate, 4)
    poles = sorted((p for p in poles if p.imag > 0), key=lambda p: p.imag)
    modes = modal(params, speed_hz=0.0, pivot="sliding").modes
    expected = sorted({(round(m.frequency_hz, 9), round(m.zeta, 12)) for m in modes})
    assert len(poles) == 2 and len(expected) == 2
    for pole, (frequency_hz, zeta) in zip(poles, expected):
        np.testing.assert_allclose(pole.imag / (2 * np.pi), frequency_hz, rtol=2e-3)
        np.testing.assert_allclose(-pole.real / abs(pole), zeta, rtol=2e-3)
