"""The page's magnification: the drawn pose, the automatic choice of ``K`` and its refusals, as known answers.

Quick tier. The drawn pose is ``p_d + K (p - p_d)`` and ``R_d exp(K log(R_d^T R))``
(``analysis/animation.py``); ``K`` is the largest of 1, 2, 5 x 10^n that draws the worst run's
99th-percentile leg error at most 5 cm, between 1 and 1e4.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from stewart_pin.analysis.animation import (
    VISIBLE_ERROR_M,
    auto_magnification,
    check_magnify,
    magnification_note,
    magnified_poses,
)

from stewart_pin.errors import InputError
from stewart_pin.model.rotations import rpy_to_matrix


class _Run:
    """What auto_magnification reads of a run: legs, their reference, a length."""

    def __init__(self, error: np.ndarray) -> None:
        error = np.asarray(error, dtype=float)
        self.l_ref = np.full((len(error), 6), 1.2)
        self.l = self.l_ref.copy()
        self.l[:, 2] += error  # the worst leg is leg 3; the others are exact

    def __len__(self) -> int:
        return len(self.l)


def _runs(*errors: float, n: int = 200) -> dict[str, _Run]:
    return {f"r{i}": _Run(np.full(n, e)) for i, e in enumerate(errors)}


def test_the_visible_error_is_5_cm():
    assert VISIBLE_ERROR_M == 0.05


@pytest.mark.parametrize(
    ("error", "K"),
    [
        (1e-3, 50.0),  # 0.05 / 1e-3 = 50: 5 x 10^1 fits exactly
        (3e-4, 100.0),  # 166.7: 1 x 10^2 fits, 2 x 10^2 does not
        (1.2e-4, 200.0),  # 416.7: 2 x 10^2
        (2e-2, 2.0),  # 2.5
        (4e-2, 1.0),  # 1.25
        (0.05, 1.0),  # at the visible size: not magnified
        (0.2, 1.0),  # larger: never shrunk
        (1e-9, 1e4),  # capped
        (0.0, 1.0),  # exact runs: nothing to magnify
    ],
)
def test_auto_magnification_known_answers(error, K):
    assert auto_magnification(_runs(error)) == pytest.approx(K, rel=1e-12)


def test_the_worst_run_sets_the_scale_and_one_spike_does_not():
    assert auto_magnification(_runs(1e-4, 1e-3)) == 50.0  # the 1 mm run, not the 0.1 mm one
    err = np.full(1000, 1e-3)
    err[500] = 0.04  # one sample in a thousand, below the 99th percentile
    assert auto_magnification({"spike": _Run(err)}) == 50.0
    err[:20] = 0.04  # 2 % of the run: now it sets the scale
    assert auto_magnification({"wide": _Run(err)}) == 1.0
    assert auto_magnification({"empty": _Run(np.zeros(0)), **_runs(1e-3)}) == 50.0  # an empty run is left out
    nan = _Run(np.full(50, np.nan))
    assert auto_magnification({"nan": nan}) == 1.0


def test_a_visible_size_of_ones_own():
    assert auto_magnification(_runs(1e-3), visible=0.01) == 10.0
    assert auto_magnification(_runs(1e-3), visible=0.5) == 500.0


def test_magnified_translation_and_rotation():
    rng = np.random.default_rng(3)
    q_ref = np.column_stack([rng.uniform(-0.05, 0.05, (5, 3)), rng.uniform(-0.2, 0.2, (5, 3))])
    q = q_ref + np.column_stack([rng.uniform(-1e-3, 1e-3, (5, 3)), rng.uniform(-2e-3, 2e-3, (5, 3))])
    for K in (0.0, 1.0, 2.0, 7.5):
        drawn = magnified_poses(q, q_ref, K)
        np.testing.assert_allclose(drawn[:, :3], q_ref[:, :3] + K * (q[:, :3] - q_ref[:, :3]), atol=1e-15)
        Rd, R, Rk = rpy_to_matrix(q_ref[:, 3:]), rpy_to_matrix(q[:, 3:]), rpy_to_matrix(drawn[:, 3:])
        dev = Rotation.from_matrix(np.einsum("nji,njk->nik", Rd, R)).as_rotvec()
        dev_drawn = Rotation.from_matrix(np.einsum("nji,njk->nik", Rd, Rk)).as_rotvec()
        # the drawn rotation's deviation is K times the true one, about the same axis
        np.testing.assert_allclose(dev_drawn, K * dev, atol=1e-12)
    np.testing.assert_allclose(magnified_poses(q, q_ref, 0.0), q_ref, atol=1e-12)
    np.testing.assert_array_equal(magnified_poses(q, q_ref, 1.0), q)


def test_a_yaw_deviation_is_magnified_as_yaw():
    q_ref = np.array([[0.0, 0.0, 1.2, 0.0, 0.0, 0.3]])
    q = q_ref + np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.01]])
    np.testing.assert_allclose(magnified_poses(q, q_ref, 3.0), [[0.0, 0.0, 1.2, 0.0, 0.0, 0.33]], atol=1e-12)


def test_check_magnify_range_and_types():
    for ok in (None, 0.0, 1, 1e4, 37.5):
        check_magnify(ok)
    for bad in (-0.1, 1e4 + 1, True, "2", float("nan"), float("inf")):
        with pytest.raises(InputError, match="magnify"):
            check_magnify(bad)


def test_magnification_note():
    assert magnification_note(1.0).startswith("true poses")
    assert magnification_note(0.0) == "reference poses (K = 0)"
    assert "magnified x50" in magnification_note(50.0)
