"""polyline_lengths: the lengths of many polylines at once, bit for bit those of polyline_length."""

import numpy as np

from missionplan.geometry.polyline import polyline_length, polyline_lengths


def test_many_equal_one_at_a_time_bit_for_bit():
    rng = np.random.default_rng(0)
    lines = [rng.normal(0, 10, (int(rng.integers(0, 40)), 3)) for _ in range(3000)]
    lines += [np.zeros((1, 3)), np.array([[0.0, 0, 0], [3, 4, 0], [3, 4, 2]])]
    many = polyline_lengths(lines)
    assert many.tolist() == [polyline_length(p) for p in lines]
    assert many[-1] == 7.0 and many[-2] == 0.0


def test_empty():
    assert polyline_lengths([]).shape == (0,)
