"""Sample-block reassembly: contiguity, gaps, repeats, channel selection, rolling window."""

from types import SimpleNamespace

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mb_analysis.blocks import BlockAssembler


def make_block(first, n, names=("x", "y"), as_dict=False, rate=1000.0):
    """Block whose sample i of channel c holds 1000 c + (first + i): the value says where it came from."""
    data = np.concatenate([1000.0 * c + first + np.arange(n) for c in range(len(names))])
    fields = dict(first_index=first, samples_per_channel=n, channel_names=list(names), data=data.tolist(),
                  sample_rate_hz=rate)
    return fields if as_dict else SimpleNamespace(**fields)


def test_contiguous_blocks_concatenate_in_order():
    asm = BlockAssembler()
    for k in range(5):
        assert asm.add(make_block(10 + 7 * k, 7, as_dict=k % 2 == 0)) == 0
    out = asm.arrays()
    assert_array_equal(out["x"], 10 + np.arange(35))
    assert_array_equal(out["y"], 1000 + 10 + np.arange(35))
    assert asm.gap_count == 0 and asm.dropped_samples == 0 and asm.samples == 35
    assert_array_equal(asm.times(), (10 + np.arange(35)) / 1000.0)


def test_gap_is_counted_and_filled_with_nan():
    asm = BlockAssembler()
    asm.add(make_block(0, 10))
    assert asm.add(make_block(15, 10)) == 5  # samples 10..14 lost
    asm.add(make_block(30, 10))  # 25..29 lost
    x = asm.channel("x")
    assert asm.gap_count == 2 and asm.dropped_samples == 10
    assert x.size == 40
    assert np.all(np.isnan(x[10:15])) and np.all(np.isnan(x[25:30]))
    finite = ~np.isnan(x)
    assert_array_equal(x[finite], np.arange(40)[finite])  # index and sample number stay in step


def test_gap_joined_when_not_filled():
    asm = BlockAssembler(fill_gaps=False)
    asm.add(make_block(0, 10))
    asm.add(make_block(15, 10))
    assert asm.dropped_samples == 5
    assert_array_equal(asm.channel("x"), np.r_[np.arange(10), 15 + np.arange(10)])


def test_repeated_and_overlapping_blocks_are_ignored():
    asm = BlockAssembler()
    asm.add(make_block(0, 10))
    asm.add(make_block(0, 10))  # a replayed duplicate
    asm.add(make_block(5, 10))  # half new
    assert asm.repeated_samples == 15 and asm.gap_count == 0
    assert_array_equal(asm.channel("x"), np.arange(15))


def test_channel_selection_and_errors():
    asm = BlockAssembler(channels=("y",))
    asm.add(make_block(0, 4, names=("x", "y", "z")))
    assert list(asm.arrays()) == ["y"]
    assert_array_equal(asm.channel("y"), 1000 + np.arange(4))
    with pytest.raises(ValueError, match="lacks channel"):
        asm.add(make_block(4, 4, names=("x",)))
    with pytest.raises(ValueError, match="samples_per_channel"):
        BlockAssembler().add({"first_index": 0, "samples_per_channel": 3, "channel_names": ["x"], "data": [1.0]})
    with pytest.raises(ValueError, match="channel must be one of"):
        asm.channel("q")


def test_rolling_window_keeps_latest_samples():
    asm = BlockAssembler(max_samples=25)
    for k in range(10):
        asm.add(make_block(10 * k, 10))
    assert asm.samples == 25 and asm.start_index == 75 and asm.dropped_samples == 0
    assert_array_equal(asm.channel("x"), 75 + np.arange(25))
    assert_array_equal(asm.times(), (75 + np.arange(25)) / 1000.0)


def test_reset_and_summary():
    asm = BlockAssembler()
    asm.add(make_block(0, 10))
    asm.add(make_block(20, 10))
    s = asm.summary()
    assert s["dropped_samples"] == 10 and s["blocks"] == 2
    asm.reset()
    asm.add(make_block(0, 5))
    assert asm.summary()["dropped_samples"] == 0 and asm.samples == 5


@pytest.mark.parametrize("max_samples", [None, 1, 700, 5000])
def test_long_streams_of_random_blocks_hold_what_a_plain_concatenation_holds(max_samples):
    """Blocks of 1-600 samples with gaps and repeats, read between blocks: what is held is, sample for sample, the
    tail of the whole stream concatenated (NaN in the gaps), whatever compaction or growth of storage happened."""
    rng = np.random.default_rng(11)
    asm = BlockAssembler(max_samples=max_samples)
    expected, first = [], 0
    for k in range(250):
        n = int(rng.integers(1, 600))
        jump = int(rng.choice([0, 0, 0, 7, -3])) if k else 0
        first = max(first + jump, 0) if k else 0
        asm.add(make_block(first, n))
        start = len(expected)
        if first > start:
            expected += [np.nan] * (first - start)
        values = list(first + np.arange(n, dtype=float))
        expected += values[len(expected) - first:] if first < len(expected) else values
        first += n
        whole = np.asarray(expected)
        held = whole if max_samples is None else whole[-max_samples:]
        assert asm.samples == held.size and asm.start_index == whole.size - held.size
        assert_array_equal(asm.channel("x"), held)
        lo = int(rng.integers(0, held.size))
        assert_array_equal(asm.segment(lo, held.size)["y"], 1000.0 + held[lo:])
