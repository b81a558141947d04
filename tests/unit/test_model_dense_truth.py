"""Truth samples at step midpoints (RK4's continuous extension): the steps are those of any other sample rate, and
the midpoint samples converge at the interpolant's order against an independent fine-step solution."""
import copy

import numpy as np
import pytest

from mb_sim import kernel
from mb_sim.params import ParameterError, resolve_params
from mb_sim.simulation import RotorSimulation, initial_state, whole_step_samples
from mb_sim.state import NCH

DT = 1e-4  # the wang2005 presets' step


def struck(dt=DT):
    """The rotor on its steady whirl at 60.5 Hz, a 2 N, 2 ms hammer blow from 2 ms on (every force path busy)."""
    sim = RotorSimulation({"dt": dt}, start="steady")
    sim.fire_hammer(peak_force_n=2.0, duration_s=2e-3, delay_s=2e-3)
    return sim


@pytest.mark.parametrize("rate, halves", [(20_000.0, 1), (2.0 / (3.0 * DT), 3)])
def test_the_trajectory_does_not_depend_on_the_truth_rate(rate, halves):
    # 10 kHz: one sample per step; 20 kHz (h = 1) and 6.67 kHz (h = 3): samples at midpoints too. Same steps, so
    # the state after 0.03 s and every sample at a whole step are the same to the bit
    whole, dense = struck(), struck()
    a = whole.advance(300, 10_000.0)
    b = dense.advance(600 // halves, rate)
    assert whole.t == dense.t == pytest.approx(0.03, abs=1e-15)
    np.testing.assert_array_equal(dense.state_vector, whole.state_vector)
    np.testing.assert_array_equal(b.as_array()[:, ::2], a.as_array()[:, ::halves])  # sample 2 i: step i h
    np.testing.assert_allclose(b.times[1::2], (np.arange(b.n // 2) + 0.5) * halves * DT, rtol=0, atol=1e-15)


def test_the_batch_kernel_keeps_its_steps_at_midpoint_sampling():
    params = [resolve_params(overrides={"speed_hz": s}) for s in (40.0, 60.5, 75.0)]
    y0 = np.column_stack([initial_state(p, "steady")[0] for p in params])
    P = np.column_stack([kernel.pack_params(p, initial_state(p, "steady")[1]) for p in params])
    channels = np.arange(NCH, dtype=np.int64)
    ends = []
    for halves, n in ((2, 100), (1, 200)):
        y = y0.copy()
        out = np.zeros((NCH, 3, n))
        kernel.integrate_batch(y, P, 0.0, DT, halves, n, 0, channels, out, np.ones(3, dtype=np.bool_),
                               np.zeros(3, dtype=np.int64), np.zeros((3, 3)))
        ends.append((y, out))
    np.testing.assert_array_equal(ends[1][0], ends[0][0])
    np.testing.assert_array_equal(ends[1][1][:, :, ::2], ends[0][1])


CHANNELS = ("laser_x", "tilt_y", "accel_x", "pivot_normal_force")  # a state, an angle, a derivative, a force


def midpoint_error(dt, t_k):
    """|midpoint sample - independent solution| per channel, for the step from t_k, and the change over it.

    The independent solution starts from the same state at t_k and takes 16 RK4 steps of dt/16 to the midpoint
    (local error 2^-4 .. 2^-5 of dt's, far below the interpolant's).
    """
    sim = struck(dt)
    rate = 2.0 / dt
    sim.advance(int(round(t_k * rate)), rate)
    fine = copy.deepcopy(sim)
    fine.set_params(dt=dt / 16.0)
    mid, ref = sim.advance(2, rate), fine.advance(2, rate)
    assert ref.times[1] == pytest.approx(mid.times[1], abs=1e-15)
    return {c: (abs(mid[c][1] - ref[c][1]), abs(mid[c][1] - mid[c][0])) for c in CHANNELS}


@pytest.mark.parametrize("t_k", [1e-3, 3e-3, 6e-3])  # before, during and after the hammer blow
def test_midpoint_samples_converge_at_the_third_order_interpolants_rate(t_k):
    # the continuous extension of classical RK4 at theta = 1/2 is third order: local error O(dt^4), so halving
    # dt divides it by 16 (a linear interpolation between the steps, O(dt^2), by 4); tolerance 10 to 25
    coarse, half = midpoint_error(DT, t_k), midpoint_error(DT / 2.0, t_k)
    for c in CHANNELS:
        ratio = coarse[c][0] / half[c][0]
        assert 10.0 < ratio < 25.0, (c, coarse[c][0], half[c][0])
        # and at the rig's step, small beside the motion over the half step: below 1 % of it (the normal force
        # hardly changes over a half step on the steady whirl: not that one)
        if c != "pivot_normal_force":
            assert coarse[c][0] < 1e-2 * coarse[c][1], (c, coarse[c])


def test_the_hammer_force_at_a_midpoint_is_the_pulse_at_that_instant():
    sim = struck()
    block = sim.advance(200, 20_000.0)
    t = block.times
    phase = (t - 2e-3) / 2e-3
    expected = np.where((phase >= 0) & (phase <= 1), 2.0 * np.sin(np.pi * np.clip(phase, 0, 1)), 0.0)
    np.testing.assert_allclose(block["hammer_force"], expected, rtol=0, atol=1e-12)
    assert np.count_nonzero(block["hammer_force"][1::2]) == 20  # the midpoints inside the 2 ms pulse (40 samples)


def test_rates_and_block_lengths_that_do_not_end_on_a_step_are_refused():
    sim = RotorSimulation()
    with pytest.raises(ParameterError, match=r"sample_rate_hz = 15000: .*half steps .*2/\(h dt\)"):
        sim.advance(10, 15_000.0)
    with pytest.raises(ParameterError, match=r"n_samples = 3 at sample_rate_hz = 20000 .*even n_samples"):
        sim.advance(3, 20_000.0)
    assert sim.t == 0.0
    # fan_ch6's step 2e-5 s: 20 kHz is 5 half steps, blocks of an even count; 10 kHz is 5 whole steps
    fan = {"dt": 2e-5}
    assert [whole_step_samples(fan, 20_000.0, n) for n in (1, 2, 3, 201)] == [2, 2, 2, 200]
    assert whole_step_samples(fan, 10_000.0, 201) == 201
