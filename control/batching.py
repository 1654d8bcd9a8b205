"""A controller's batched form: one object that steps N runs at once on (N, 6) arrays.

Every controller of this layer keeps its state in arrays over the six legs and computes its
command with elementwise operations (and reductions over a leg's own rules), so the same code
steps N runs when its state has a leading axis of N runs. :meth:`Batchable.batched` gives such
a twin: reset on an (N, 6) measurement, its ``step`` takes (N, 6) lengths and a reference of
(N, 6) arrays and returns (N, 6) commands, its ``report`` (N, 6) arrays. Row ``i`` of every
output equals, bit for bit, what the single-run controller computes from row ``i`` of the inputs
(the operations are the same on the same numbers; ``tests/test_controller_batch.py`` checks
every registered controller).

Runs may share a batched form only when their controllers are alike:
:meth:`Batchable.batch_key` is the pickled class and state of a controller before it runs
(pickled without its memo, so that which objects two attributes share does not count), so two
controllers with the same key compute the same commands from the same inputs (a Monte-Carlo
study's runs of one controller share their gains and nominal model).

A batched step never raises for one run's sake: the rows whose single-run step would have
raised (a non-finite input, state or command) are in :attr:`Batchable.row_errors` after the
step, each with the very error the single run raises (same type, same message); the other rows
are computed as usual.

A controller of one's own joins by subclassing :class:`Batchable`: shape its state from the
first measurement (``np.zeros(np.shape(lengths))``, not ``np.zeros(6)``), index with ``...``,
reduce over the last axis, read its inputs through ``self._vector`` and end its step with
``self._check(t, lengths, (l, ld, ldd), u=u, ...)`` (which raises for a single run and records
the failing rows of a batch). Then check its batched form against its single runs, as
``tests/test_controller_batch.py`` does for the registered ones.
"""

from __future__ import annotations

import copy
import io
import pickle
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import ControlInputError, ControllerStateError
from .model import vector6

__all__ = ["Batchable", "check_finite", "row_failures"]


def row_failures(
    t: float,
    lengths: np.ndarray,
    reference: tuple[np.ndarray, np.ndarray, np.ndarray],
    checks: Sequence[tuple[str, np.ndarray]],
    trigger: str | None = None,
) -> dict[int, Exception]:
    """The rows of a batched step that their single-run step would have failed, each with its error.

    Args:
        t: Sample time [s] (in the error's message).
        lengths: The measured lengths, shape (N, 6) [m].
        reference: ``(l, ld, ldd)``, each (N, 6).
        checks: ``(name, array)`` in the order the single-run step checks them; each array has
            N rows (any shape after the first axis).
        trigger: The name of the one of ``checks`` whose non-finite rows fail (``None``: a row
            fails when its input or any of ``checks`` is not finite in it).

    Returns:
        Row -> the error the single run raises for it: a bad input named first (``lengths``,
        then ``reference.l``, ``.ld``, ``.ldd``), else the first state or command in ``checks``
        that is not finite (:class:`ControllerStateError`). Empty when every row is finite.
    """

    def row_sums(arr: np.ndarray) -> np.ndarray:
        return arr.reshape(arr.shape[0], -1).sum(axis=1)

    # a row whose sums are all finite is finite (a NaN or an infinity never sums to a finite
    # value); a sum that overflows flags a finite row, which the exact check below then clears
    # (numpy's warnings of such sums are no news: the rows are named below)
    with np.errstate(over="ignore", invalid="ignore"):
        if trigger is not None:
            total = row_sums(dict(checks)[trigger])
        else:
            total = row_sums(lengths)
            for arr in (*reference, *(a for _, a in checks)):
                total = total + row_sums(arr)
    bad = ~np.isfinite(total)
    if not bad.any():
        return {}
    out: dict[int, Exception] = {}
    for r in np.flatnonzero(bad).tolist():
        try:
            vector6(lengths[r], "lengths")
            for name, arr in zip(("reference.l", "reference.ld", "reference.ldd"), reference):
                vector6(arr[r], name)
            for name, arr in checks:  # the trigger among them: a flagged row always names one
                if not np.isfinite(arr[r]).all():
                    raise ControllerStateError(t, name)
        except Exception as exc:  # the error the single run raises, kept for the run's record
            out[r] = exc
    return out


def check_finite(t: float, **arrays: np.ndarray) -> None:
    """Raise :class:`ControllerStateError` naming the first of ``arrays`` (in order) that is not finite."""
    for name, arr in arrays.items():
        if not np.all(np.isfinite(arr)):
            raise ControllerStateError(t, name)


class Batchable:
    """What makes a controller of this layer steppable over N runs at once (see the module doc).

    Attributes:
        rows: ``None`` for a single run's controller (arrays of shape (6,)); N for a batched form.
        row_errors: After a batched step, the rows whose single-run step would have raised,
            with that error (empty for a single run's controller, which raises).
    """

    rows: int | None = None
    row_errors: dict[int, Exception] = {}  # noqa: RUF012  (replaced per step, never mutated)

    def batch_key(self) -> bytes | None:
        """The pickled class and state: equal for controllers that compute the same commands (``None``: cannot be told)."""
        if self.rows is not None:
            return None
        buffer = io.BytesIO()
        pickler = pickle.Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL)
        # no memo: an object shared by two attributes is written twice, so equal states give equal bytes
        pickler.fast = True
        try:
            pickler.dump((type(self), self.__dict__))
        except Exception:  # a state that does not pickle (a user's callback, a cycle): this controller runs alone
            return None
        return buffer.getvalue()

    def batched(self, rows: int) -> Any:
        """A twin of this controller that steps ``rows`` runs at once (reset it on (rows, 6) lengths)."""
        if isinstance(rows, bool) or not (isinstance(rows, int) and rows >= 1):
            raise ControlInputError(f"rows: the batch's number of runs, an int >= 1; got {rows!r}")
        twin = copy.deepcopy(self)
        twin.rows = rows
        twin.row_errors = {}
        return twin

    def _vector(self, value: Any, name: str, check_finite: bool = True) -> np.ndarray:
        """``value`` as (6,) (a single run: finite unless told otherwise) or (rows, 6) (shape only: rows fail one by one)."""
        if self.rows is None:
            return vector6(value, name, check_finite)
        return vector6(value, name, False, rows=self.rows)

    def _check(self, t: float, lengths: np.ndarray, reference: tuple[np.ndarray, ...], **state: np.ndarray) -> None:
        """After the command: a single run raises on the first non-finite array; a batch records its failing rows."""
        if self.rows is None:
            check_finite(t, **state)
            return
        self.row_errors = row_failures(t, lengths, reference, list(state.items()))  # type: ignore[arg-type]
