"""A HiGHS linear program kept between solves whose rows change: rows edited in place, the last basis kept.

The trunk's program (:mod:`core.refs.trunk_program`) is solved again and again for one design: its corrections
change right-hand sides, its cutting planes add the joint-speed rows of more samples, and the lift-off taper
changes the rows of the lift-offs' steps. Built from nothing, each solve takes some 25 ms at 200 Hz; from the
last optimal basis a few. :class:`WarmProgram` matches the new matrix's rows to the kept model's (by a random
projection, then compared exactly), adds the rows that came, frees the rows that went (no bounds; deleting
them would make the basis invalid), sets every row's bounds, and lets the dual simplex start from where it
stopped. Where the columns or the cost change, or the freed rows pile up, it builds the model anew.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

__all__ = ["WarmProgram"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
#: Above this share of the rows changed, a new model is built rather than the kept one edited [-].
REBUILD_SHARE = 0.5


@dataclass
class _Kept:
    """The model and its rows in HiGHS' order (CSR), their fingerprints, and each row of the last ``A``'s row there."""

    h: highspy.Highs
    rows: sp.csr_matrix
    c: FloatArray
    lower: FloatArray
    fingerprint: FloatArray
    order: IntArray


class WarmProgram:
    """min c·x subject to lo ≤ A·x ≤ hi and x ≥ lower, solved from the last optimal basis where that pays.

    Rows of an earlier ``A`` that the new one lacks stay in the model, free (no bounds): deleting them would
    make the basis invalid, and a row that went often comes back (the taper switched off and on).

    Example:
        >>> w = WarmProgram()
        >>> A = sp.csr_matrix(np.array([[1.0, 1.0]]))
        >>> w.solve(np.array([1.0, 2.0]), np.zeros(2), A, np.array([1.0]), np.array([np.inf]))
        array([1., 0.])
    """

    def __init__(self) -> None:
        self._kept: _Kept | None = None
        self._projection = np.empty(0)
        self.rebuilds = 0  #: How many times a model was built from nothing (for tests and benchmarks).

    def solve(
        self, c: FloatArray, lower: FloatArray, A: sp.csr_matrix, lo: FloatArray, hi: FloatArray
    ) -> FloatArray | None:
        """The optimal x, or None where the program has none (infeasible or unbounded).

        Args:
            c: Cost per column (n,).
            lower: Lower bound per column (n,); no upper bounds.
            A: Rows (m, n), CSR.
            lo: Lower bound per row (m,), −inf where none.
            hi: Upper bound per row (m,), +inf where none.

        Raises:
            ValueError: A NaN in the data, or a lower bound of +inf or an upper one of −inf (HiGHS would refuse
                them and keep the last program's).
        """
        _refuse_bad_data(c, lower, lo, hi)
        A = sp.csr_matrix(A, copy=True)
        A.sum_duplicates()  # canonical rows: sorted, each entry once (equal rows, equal fingerprints)
        fingerprint = self._fingerprint(A)
        kept = self._kept
        if kept is None or not self._edit(kept, A, fingerprint, c, lower):
            kept = self._build(A, c, lower, fingerprint)
        count = kept.rows.shape[0]
        row_lo, row_hi = np.full(count, -np.inf), np.full(count, np.inf)
        row_lo[kept.order], row_hi[kept.order] = lo, hi
        rows = np.arange(count, dtype=np.int32)
        _ok(kept.h.changeRowsBounds(count, rows, row_lo, row_hi), "changeRowsBounds")  # type: ignore[attr-defined]
        _ok(kept.h.run(), "run")
        if kept.h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        return np.asarray(kept.h.getSolution().col_value, dtype=np.float64)

    def _fingerprint(self, A: sp.csr_matrix) -> FloatArray:
        """One number per row: equal rows give equal numbers, different rows almost surely different ones.

        The projection depends on the column count only (a fixed seed): the kept model's fingerprints stay
        comparable, and :meth:`_edit` rebuilds where the columns changed.
        """
        if self._projection.size != A.shape[1]:
            self._projection = np.random.default_rng(0).uniform(1.0, 2.0, A.shape[1])
        return np.asarray(A @ self._projection, dtype=np.float64)

    def _build(self, A: sp.csr_matrix, c: FloatArray, lower: FloatArray, fingerprint: FloatArray) -> _Kept:
        """A new model of the rows of ``A`` (their bounds set by the caller)."""
        m, n = A.shape
        csc = A.tocsc()
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n, m
        lp.col_cost_, lp.col_lower_, lp.col_upper_ = c, lower, np.full(n, np.inf)
        lp.row_lower_, lp.row_upper_ = np.full(m, -np.inf), np.full(m, np.inf)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = csc.indptr, csc.indices, csc.data
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        _ok(h.passModel(lp), "passModel")
        self.rebuilds += 1
        self._kept = _Kept(h, A, c.copy(), lower.copy(), fingerprint, np.arange(m))
        return self._kept

    def _edit(self, kept: _Kept, A: sp.csr_matrix, fingerprint: FloatArray, c: FloatArray, lower: FloatArray) -> bool:
        """Give the kept model every row of ``A`` (adding the new ones); False where a new model is the better way."""
        if A.shape[1] != kept.rows.shape[1] or not (np.array_equal(c, kept.c) and np.array_equal(lower, kept.lower)):
            return False
        there, new = _matched(kept.fingerprint, fingerprint)
        if (A[new] != kept.rows[there]).nnz:  # a fingerprint's coincidence: not the same rows after all
            return False
        came = np.setdiff1d(np.arange(A.shape[0]), new)
        if kept.rows.shape[0] + came.size > (1.0 + REBUILD_SHARE) * A.shape[0]:
            return False
        order = np.empty(A.shape[0], dtype=np.intp)
        order[new] = there
        if came.size:
            part = A[came]
            free = np.full(came.size, np.inf)
            starts, index = part.indptr[:-1].astype(np.int32), part.indices.astype(np.int32)
            if kept.h.addRows(came.size, -free, free, part.nnz, starts, index, part.data) == _ERROR:
                return False  # the model is as it was: build a new one
            order[came] = kept.rows.shape[0] + np.arange(came.size)
            kept.rows = sp.vstack((kept.rows, part), format="csr")
            kept.fingerprint = np.concatenate((kept.fingerprint, fingerprint[came]))
        kept.order = order
        return True


_ERROR = highspy.HighsStatus.kError


def _ok(status: highspy.HighsStatus, call: str) -> None:
    """Raise where HiGHS refused a call: the model would still be the last program's."""
    if status == _ERROR:
        raise RuntimeError(f"HiGHS refused {call} (an internal error of the trunk's program, please report it)")


def _refuse_bad_data(c: FloatArray, lower: FloatArray, lo: FloatArray, hi: FloatArray) -> None:
    """Refuse NaNs and bounds at the wrong infinity, which HiGHS refuses (its model would stay the last one's)."""
    for name, values in (("c", c), ("lower", lower), ("lo", lo), ("hi", hi)):
        if np.any(np.isnan(values)):
            raise ValueError(f"{name} holds NaN at {int(np.flatnonzero(np.isnan(values))[0])}")
    for name, values, wrong in (("lower", lower, np.inf), ("lo", lo, np.inf), ("hi", hi, -np.inf)):
        if np.any(values == wrong):
            raise ValueError(f"{name} is {wrong:g} at {int(np.flatnonzero(values == wrong)[0])}")


def _matched(old: FloatArray, new: FloatArray) -> tuple[IntArray, IntArray]:
    """Pairs (old row, new row) with equal fingerprints, each row in at most one pair (repeats paired in order)."""
    values, ids = np.unique(np.concatenate((old, new)), return_inverse=True)
    old_key, new_key = (_occurrence_keys(part, values.size) for part in (ids[: old.size], ids[old.size :]))
    _, i_old, i_new = np.intersect1d(old_key, new_key, assume_unique=True, return_indices=True)
    return i_old.astype(np.intp), i_new.astype(np.intp)


def _occurrence_keys(ids: NDArray[np.intp], count: int) -> NDArray[np.int64]:
    """A unique key per entry: its id and how many equal ids came before it."""
    by_id = np.argsort(ids, kind="stable")
    sorted_ids = ids[by_id]
    first = np.searchsorted(sorted_ids, sorted_ids, side="left")
    rank = np.empty(ids.size, dtype=np.int64)
    rank[by_id] = np.arange(ids.size) - first
    return rank * count + ids.astype(np.int64)
