"""The sampled-data check's decay estimator on responses whose rate is known in closed form.

:func:`stewart_pin.control.loop_check.decay_rate` reads a response's dominant rate off the
root-sum-square of windows of 20 samples, between the middle and the last window above the
round-off floor (or, for a growing response, up to where it has grown a hundredfold). On
``z_k = r^k`` each window is ``r^20`` times the one before, so the rate is ``r`` to round-off;
on a sum of two modes the faster one must have died out by the windows read.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from stewart_pin.control.loop_check import CEILING, WINDOW, decay_rate

pytestmark = pytest.mark.quick

K = np.arange(300.0)[:, None]


def _legs(*columns: np.ndarray) -> np.ndarray:
    return np.hstack([np.broadcast_to(c, (300, 1)) for c in columns])


@pytest.mark.parametrize("r", [0.5, 0.9, 0.99, 1.0, 1.01, 1.05, 1.3])  # 1.3^20 = 190: past the ceiling at once
def test_a_geometric_response_decays_or_grows_at_its_ratio(r):
    z = _legs(*(s * r**K for s in (1.0, -2.0, 0.5, 3.0, 1e-3, 7.0)))
    assert decay_rate(z) == pytest.approx(r, rel=1e-12)


def test_the_rate_is_read_after_a_faster_mode_has_died_out():
    """``0.98^k + 10 0.9^k``: read from the middle window on, the fast mode is 1e-7 of the slow;
    read from the first quarter it is 6 % of it and the rate 2e-4 off (a wrong window shows)."""
    z = _legs(0.98**K + 10 * 0.9**K)
    assert abs(decay_rate(z) - 0.98) < 1e-6


def test_a_growing_response_is_read_up_to_where_it_grew_a_hundredfold():
    """``1.04^k`` past a transient ``40 0.85^k``: windows from the first growth past ``CEILING`` times the
    first window, halved, to it; the rate is the growing mode's, and what the response does after
    the ceiling (where it may have left the linear range: here it stops growing) is not read."""
    grow = 1.04**K + 40 * 0.85**K
    z = _legs(grow)
    assert abs(decay_rate(z) - 1.04) < 1e-6
    w = np.sqrt((z[:300].reshape(-1, WINDOW, 1) ** 2).sum(axis=1))[:, 0]
    last = int(np.nonzero(w > CEILING * w[0])[0][0])
    assert 2 <= last < w.size - 1  # the ceiling is crossed inside the response, not at its end
    wild = grow.copy()
    wild[WINDOW * (last + 1) :] = wild[WINDOW * (last + 1)]  # saturated, after the windows read
    assert abs(decay_rate(_legs(wild)) - 1.04) < 1e-6


def test_the_largest_legs_rate_is_the_loops_and_special_responses_have_theirs():
    z = _legs(0.5**K, 0.95**K, 0.7**K, 0.2**K, 0.9**K, 0.6**K)
    assert decay_rate(z) == pytest.approx(0.95, rel=1e-12)
    # a response at round-off within two windows is faster than anything measured: rate 0
    assert decay_rate(_legs(*(0.3**K for _ in range(6)))) == 0.0  # 0.3^20 = 3.5e-11, below the floor
    fast = np.zeros((300, 1))
    fast[0] = 1.0
    assert decay_rate(np.hstack([fast] * 6)) == 0.0
    # windows of exact norms 1 and 1/2, then nothing: the rate between the two, (1/2)^(1/20)
    step = np.zeros((300, 1))
    step[0], step[WINDOW] = 1.0, 0.5
    assert decay_rate(np.hstack([step] * 6)) == pytest.approx(0.5 ** (1 / WINDOW), rel=1e-12)
    # a response that overflows is unstable, whatever the other legs do
    bad = _legs(0.5**K, 0.5**K, 0.5**K, 0.5**K, 0.5**K, 0.5**K).copy()
    bad[150, 3] = np.inf
    assert decay_rate(bad) == math.inf
    # a response whose round-off floor is reached is read only above it
    noisy = 0.8**K + 1e-13 * np.cos(1.7 * K)
    assert abs(decay_rate(_legs(noisy)) - 0.8) < 1e-6
