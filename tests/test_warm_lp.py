"""The kept HiGHS program (core.refs.warm_lp): edited rows give the optimum of a program solved from nothing."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from core.refs.warm_lp import WarmProgram


def _rows(rng: np.random.Generator, count: int, n: int) -> sp.csr_matrix:
    """``count`` sparse random rows over ``n`` columns."""
    return sp.random(count, n, density=0.3, random_state=rng, format="csr", data_rvs=lambda k: rng.normal(size=k))


def _bounds(rng: np.random.Generator, A: sp.csr_matrix, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row bounds that ``x0`` keeps, one-sided on some rows."""
    ax = A @ x0
    lo, hi = ax - rng.uniform(0.0, 1.0, ax.size), ax + rng.uniform(0.0, 1.0, ax.size)
    lo[rng.random(ax.size) < 0.3] = -np.inf
    hi[rng.random(ax.size) < 0.3] = np.inf
    return lo, hi


def _cold(c: np.ndarray, A: sp.csr_matrix, lo: np.ndarray, hi: np.ndarray) -> float | None:
    """The optimal value by scipy's linprog, from nothing (None where it has no solution)."""
    up, down = np.isfinite(hi), np.isfinite(lo)
    A_ub = sp.vstack((A[up], -A[down]), format="csr")
    b_ub = np.concatenate((hi[up], -lo[down]))
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=(0.0, None), method="highs")
    return float(res.fun) if res.status == 0 else None


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 12))
def test_edited_rows_reach_the_optimum_of_a_new_program(seed: int, n: int) -> None:
    """Rows dropped, added, changed and reordered, bounds moved, and now and then no solution at all: each solve
    of the kept program gives linprog's optimal value, or None where linprog finds none."""
    rng = np.random.default_rng(seed)
    c, lower = rng.uniform(0.1, 1.0, n), np.zeros(n)
    w = WarmProgram()
    A = _rows(rng, 3 * n, n)
    for step in range(6):
        x0 = rng.uniform(0.0, 1.0, n)
        lo, hi = _bounds(rng, A, x0)
        if step == 3:  # contradictory bounds on one row: no solution
            lo[0], hi[0] = 1.0, -1.0
        x = w.solve(c, lower, A, lo, hi)
        expected = _cold(c, A, lo, hi)
        if expected is None:
            assert x is None
        else:
            assert x is not None
            assert float(c @ x) == pytest.approx(expected, rel=1e-7, abs=1e-9)
            assert np.all(x >= -1e-9)
            ax = A @ x
            assert np.all(ax >= lo - 1e-7) and np.all(ax <= hi + 1e-7)
        keep = rng.random(A.shape[0]) < 0.8
        changed = _rows(rng, max(1, A.shape[0] // 10), n)
        A = sp.vstack((A[keep], changed), format="csr")
        A = A[rng.permutation(A.shape[0])]
    assert w.rebuilds < 6  # edited, not rebuilt every time


def test_rows_that_return_are_found_again_and_the_model_is_built_once() -> None:
    """The taper's switch in small: rows go and come back; the model is built once and grows by the new rows only."""
    rng = np.random.default_rng(3)
    n = 6
    c, lower = rng.uniform(0.1, 1.0, n), np.zeros(n)
    base, extra = _rows(rng, 20, n), _rows(rng, 4, n)
    x0 = rng.uniform(0.0, 1.0, n)
    w = WarmProgram()
    for A in (base, sp.vstack((base, extra), format="csr"), base, sp.vstack((extra, base), format="csr")):
        lo, hi = _bounds(rng, A, x0)
        x = w.solve(c, lower, A, lo, hi)
        expected = _cold(c, A, lo, hi)
        assert x is not None and expected is not None
        assert float(c @ x) == pytest.approx(expected, rel=1e-7, abs=1e-9)
    assert w.rebuilds == 1
    assert w._kept is not None and w._kept.rows.shape[0] == 24


def test_a_new_cost_builds_a_new_model() -> None:
    rng = np.random.default_rng(5)
    A = _rows(rng, 10, 4)
    lo, hi = _bounds(rng, A, np.full(4, 0.5))
    w = WarmProgram()
    for c in (np.ones(4), np.array([1.0, 2.0, 3.0, 4.0])):
        x = w.solve(c, np.zeros(4), A, lo, hi)
        assert x is not None and float(c @ x) == pytest.approx(_cold(c, A, lo, hi), abs=1e-9)
    assert w.rebuilds == 2


def test_rows_with_equal_fingerprints_but_other_entries_are_not_taken_for_each_other(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where fingerprints coincide (here: every row's is 0), the exact comparison catches it: a new model."""
    monkeypatch.setattr(WarmProgram, "_fingerprint", lambda self, A: np.zeros(A.shape[0]))
    rng = np.random.default_rng(11)
    n = 5
    c, x0 = rng.uniform(0.1, 1.0, n), rng.uniform(0.0, 1.0, n)
    w = WarmProgram()
    for _ in range(3):
        A = _rows(rng, 12, n)
        lo, hi = _bounds(rng, A, x0)
        x = w.solve(c, np.zeros(n), A, lo, hi)
        assert x is not None and float(c @ x) == pytest.approx(_cold(c, A, lo, hi), rel=1e-7, abs=1e-9)
    assert w.rebuilds == 3


def test_new_column_bounds_build_a_new_model_with_their_optimum() -> None:
    """Only the rows are edited: a change of the columns' lower bounds is a new program (checked by linprog)."""
    rng = np.random.default_rng(8)
    n = 4
    A = _rows(rng, 10, n)
    lo, hi = _bounds(rng, A, np.full(n, 2.0))
    c = np.ones(n)
    w = WarmProgram()
    for lower in (np.zeros(n), np.full(n, 1.0)):
        x = w.solve(c, lower, A, lo, hi)
        up, down = np.isfinite(hi), np.isfinite(lo)
        res = linprog(
            c,
            A_ub=sp.vstack((A[up], -A[down])),
            b_ub=np.concatenate((hi[up], -lo[down])),
            bounds=[(b, None) for b in lower],
            method="highs",
        )
        assert res.status == 0 and x is not None and float(c @ x) == pytest.approx(res.fun, abs=1e-9)
        assert np.all(x >= lower - 1e-9)
    assert w.rebuilds == 2


def test_rows_given_with_repeated_entries_are_their_sums() -> None:
    """A CSR matrix whose entries repeat (not canonical) means their sums, in a new model and in an edited one."""
    c = np.array([1.0, 1.0])
    w = WarmProgram()
    first = sp.csr_matrix(np.array([[1.0, 0.0]]))
    assert w.solve(c, np.zeros(2), first, np.array([1.0]), np.array([np.inf])) == pytest.approx([1.0, 0.0])
    # x1 ≥ 1 again, and 0.5·x2 + 0.5·x2 ≥ 3 written as two entries of one row.
    repeated = sp.csr_matrix((np.array([1.0, 0.5, 0.5]), np.array([0, 1, 1]), np.array([0, 1, 3])), shape=(2, 2))
    assert not repeated.has_canonical_format
    x = w.solve(c, np.zeros(2), repeated, np.array([1.0, 3.0]), np.array([np.inf, np.inf]))
    assert x == pytest.approx([1.0, 3.0])


def test_an_unbounded_program_has_no_optimum() -> None:
    w = WarmProgram()
    assert (
        w.solve(np.array([-1.0]), np.zeros(1), sp.csr_matrix(np.ones((1, 1))), np.array([0.0]), np.array([np.inf]))
        is None
    )


@pytest.mark.parametrize(
    ("lo", "hi", "message"),
    [
        (np.array([np.nan]), np.array([1.0]), "lo holds NaN at 0"),
        (np.array([np.inf]), np.array([np.inf]), "lo is inf at 0"),
        (np.array([0.0]), np.array([-np.inf]), "hi is -inf at 0"),
    ],
)
def test_bounds_that_highs_would_refuse_are_refused_here(lo: np.ndarray, hi: np.ndarray, message: str) -> None:
    """Refused before HiGHS sees them: HiGHS would keep the last program's bounds and solve that one."""
    w = WarmProgram()
    A = sp.csr_matrix(np.ones((1, 2)))
    assert w.solve(np.ones(2), np.zeros(2), A, np.array([1.0]), np.array([np.inf])) is not None
    with pytest.raises(ValueError, match=f"^{message}$"):
        w.solve(np.ones(2), np.zeros(2), A, lo, hi)
