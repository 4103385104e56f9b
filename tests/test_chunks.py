"""Chunked evaluation (toolkit.batch.chunks): a mapped CasADi function equals the per-item
function item by item (column and matrix inputs, padded last chunks, in-place and copied
paths), the row checks and budgets, and the ordered thread pool's order and window."""

from __future__ import annotations

import os
import threading

import casadi as ca
import numpy as np
import pytest

from toolkit import InputError
from toolkit.batch.chunks import (
    DEFAULT_MEMORY_BUDGET,
    MAX_ITEMS,
    MappedFunction,
    as_budget,
    as_rows,
    as_workers,
    check_output_bytes,
    chunk_counts,
    default_workers,
    mapped,
    ordered,
)
from toolkit.cache import CompileInfo
from toolkit.fast import Memo


def _column_function() -> ca.Function:
    """f(q 3, s 1) = (s · [sin q0, q1 q2], the 2 × 3 matrix [q; 2 q])."""
    q, s = ca.SX.sym("q", 3), ca.SX.sym("s")
    return ca.Function("f", [q, s], [s * ca.vertcat(ca.sin(q[0]), q[1] * q[2]), ca.horzcat(q, 2 * q).T])


def _matrix_function() -> ca.Function:
    """g(A 2 × 3, x 3) = (A x, Aᵀ)."""
    A, x = ca.SX.sym("A", 2, 3), ca.SX.sym("x", 3)
    return ca.Function("g", [A, x], [A @ x, A.T])


def _expected_f(Q, S):
    first = np.stack([S[:, 0] * np.sin(Q[:, 0]), S[:, 0] * Q[:, 1] * Q[:, 2]], axis=1)
    return first, np.stack([Q, 2 * Q], axis=1)


@pytest.fixture(scope="module")
def f8():
    return MappedFunction(_column_function(), chunk=8, compiled=False)


@pytest.mark.parametrize("m", [1, 5, 8])
def test_call_equals_the_item_function_row_by_row(f8, m):
    """Up to a chunk of items (padded when fewer): each row equals the closed form and CasADi's
    own call of the per-item function."""
    rng = np.random.default_rng(m)
    Q, S = rng.normal(size=(m, 3)), rng.normal(size=(m, 1))
    first, second = f8(Q, S)
    assert first.shape == (m, 2) and second.shape == (m, 2, 3)
    e1, e2 = _expected_f(Q, S)
    np.testing.assert_allclose(first, e1, rtol=1e-14)
    np.testing.assert_array_equal(second, e2)
    item = f8.item
    for k in range(m):
        np.testing.assert_array_equal(first[k], np.array(item(Q[k], S[k])[0]).ravel())


def test_matrix_inputs_and_outputs_keep_their_orientation():
    """A 2 × 3 matrix input per item (rows of (m, 2, 3)): A x and Aᵀ by numpy, 11 items on
    chunks of 4."""
    g = MappedFunction(_matrix_function(), chunk=4, compiled=False)
    rng = np.random.default_rng(0)
    A, x = rng.normal(size=(11, 2, 3)), rng.normal(size=(11, 3))
    Ax, At = g.rows(A, x)
    np.testing.assert_allclose(Ax, np.einsum("kij,kj->ki", A, x), rtol=1e-14)
    np.testing.assert_array_equal(At, np.swapaxes(A, 1, 2))
    assert g.out_shapes == [(2, 1), (3, 2)]


@pytest.mark.parametrize("n", [0, 7, 8, 25])
def test_rows_in_place_and_copied_paths_agree(f8, n):
    """n items on chunks of 8: C-contiguous inputs (full chunks evaluated in place) and
    Fortran-ordered copies (all through the copying call) both give the closed form."""
    rng = np.random.default_rng(n)
    Q, S = rng.normal(size=(n, 3)), rng.normal(size=(n, 1))
    e1, e2 = _expected_f(Q, S)
    for q, s in ((Q, S), (np.asfortranarray(Q), np.asfortranarray(S))):
        first, second = f8.rows(q, s)
        assert first.shape == (n, 2) and second.shape == (n, 2, 3)
        np.testing.assert_allclose(first, e1, rtol=1e-14)
        np.testing.assert_array_equal(second, e2)


def test_rows_writes_into_given_arrays(f8):
    Q, S = np.arange(60.0).reshape(20, 3) / 10, np.ones((20, 1))
    out = f8.stored(20)
    assert [a.shape for a in out] == [(20, 1, 2), (20, 3, 2)]
    first, second = f8.rows(Q, S, out=out)
    assert np.shares_memory(first, out[0]) and np.shares_memory(second, out[1])
    np.testing.assert_allclose(out[0][:, 0, :], _expected_f(Q, S)[0], rtol=1e-14)


def test_threads_each_evaluate_their_own_chunks(f8):
    """Four threads × 200 calls on their own inputs: each always reads its own answers."""
    errors = []

    def worker(k):
        Q, S = np.full((5, 3), 0.1 * k), np.full((5, 1), float(k))
        expected = _expected_f(Q, S)[0]
        for _ in range(200):
            if not np.allclose(f8(Q, S)[0], expected, rtol=1e-14):
                errors.append(k)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(1, 5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


def test_uncompiled_map_says_so(f8):
    assert f8.compile_info.compiled is False and "disabled" in f8.compile_info.detail
    assert f8.function.n_in() == 2 and f8.function.size_in(0) == (3, 8)


def test_mapped_builds_once_per_key():
    class Robot:
        memo = Memo()

    builds = []

    def build():
        builds.append(1)
        return _column_function()

    robot = Robot()
    a = mapped(robot, "fk", build, 4, False)
    assert mapped(robot, "fk", build, 4, False) is a and len(builds) == 1
    assert mapped(robot, "fk", build, 8, False) is not a and len(builds) == 2


# -- row checks and budgets -------------------------------------------------------------------


def test_as_rows_accepts_and_normalises():
    """A single item becomes one row; integers become floats; a Fortran array comes back
    C-contiguous and equal; a tuple width checks matrix items."""
    np.testing.assert_array_equal(as_rows([1, 2, 3], 3, "q"), [[1.0, 2.0, 3.0]])
    rows = as_rows(np.asfortranarray(np.arange(12).reshape(4, 3)), 3, "q")
    assert rows.dtype == np.float64 and rows.flags.c_contiguous
    np.testing.assert_array_equal(rows, np.arange(12).reshape(4, 3))
    assert as_rows(np.zeros((5, 2, 3)), (2, 3), "A").shape == (5, 2, 3)
    assert as_rows(np.zeros((0, 3)), 3, "q").shape == (0, 3)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ("abc", r"expected an array of shape \(N, 3\), got 'abc'"),
        (np.zeros((4, 2)), r"expected shape \(N, 3\), got \(4, 2\)"),
        (np.zeros(4), r"expected shape \(N, 3\), got \(4,\)"),
        ([[1, 2, 3], [4, 5]], r"shape \(N, 3\)"),
        ([[1, 2, "x"]], r"expected an array of numbers of shape \(N, 3\)"),
        ([[True, False, True]], r"expected an array of numbers of shape \(N, 3\)"),
        ([[0, 0, 0], [1, np.nan, 2]], r"row 1 is not finite"),
        ([[0, 0, 0], [0, 0, 0], [np.inf, 0, 0]], r"row 2 is not finite"),
    ],
)
def test_as_rows_refusals_name_the_argument(value, match):
    with pytest.raises(InputError, match=match) as error:
        as_rows(value, 3, "q")
    assert error.value.field == "q"


def test_as_rows_refuses_too_many_rows_before_copying():
    """A zero-copy view of MAX_ITEMS + 1 rows (np.broadcast_to) is refused from its shape; one
    of 10⁸ rows against a 512 MiB budget (2.4 GB to copy) says the sizes."""
    huge = np.broadcast_to(np.zeros(3), (MAX_ITEMS + 1, 3))
    with pytest.raises(InputError, match=f"at most {MAX_ITEMS:,} rows, got {MAX_ITEMS + 1:,}"):
        as_rows(huge, 3, "q")
    many = np.broadcast_to(np.zeros(3), (10**8, 3))
    with pytest.raises(
        InputError, match=r"100,000,000 rows: their copy and results would take 3,052 MiB, more than"
    ):
        as_rows(many, 3, "q", budget=DEFAULT_MEMORY_BUDGET, row_bytes=8)
    assert as_rows(np.zeros((1000, 3)), 3, "q", budget=2**20).shape == (1000, 3)


def test_check_output_bytes():
    check_output_bytes(2**20, 2**20, "J")
    with pytest.raises(
        InputError, match="the results would take 2 MiB, more than the memory budget of 1 MiB"
    ) as e:
        check_output_bytes(2**21, 2**20, "J")
    assert e.value.field == "J"


def test_workers_and_budget_checks():
    assert default_workers() == len(os.sched_getaffinity(0))
    assert as_workers(None) == default_workers() and as_workers(3) == 3
    assert as_budget(None) == DEFAULT_MEMORY_BUDGET and as_budget(2**20) == 2**20
    for bad in (0, 257, 2.0, True):
        with pytest.raises(InputError) as error:
            as_workers(bad)
        assert error.value.field == "workers"
    for bad in (2**20 - 1, 2**50 + 1, "1G"):
        with pytest.raises(InputError) as error:
            as_budget(bad)
        assert error.value.field == "memory_budget"


@pytest.mark.parametrize(
    ("samples", "chunk", "expected"),
    [(0, 8, []), (5, 8, [5]), (8, 8, [8]), (17, 8, [8, 8, 1]), (24, 8, [8, 8, 8])],
)
def test_chunk_counts(samples, chunk, expected):
    assert chunk_counts(samples, chunk) == expected


# -- the ordered pool ------------------------------------------------------------------------


def test_ordered_yields_in_order_though_work_ends_out_of_order():
    """Work k waits until work k + 1 has finished (but the last): the ends are in reverse order,
    the results still come in the order of k; the same as one thread."""
    count = 6
    done = [threading.Event() for _ in range(count)]

    def work(k):
        if k + 1 < count:
            assert done[k + 1].wait(10.0)
        done[k].set()
        return k * k

    assert list(ordered(work, count, workers=count, window=count)) == [k * k for k in range(count)]
    assert list(ordered(lambda k: k * k, count, workers=1)) == [k * k for k in range(count)]


def test_ordered_keeps_at_most_window_in_flight():
    """Started but not yet yielded: never more than ``window`` (counted, not timed)."""
    lock = threading.Lock()
    state = {"started": 0, "yielded": 0, "most": 0}

    def work(k):
        with lock:
            state["started"] += 1
            state["most"] = max(state["most"], state["started"] - state["yielded"])
        return k

    for k in ordered(work, 200, workers=4, window=3):
        with lock:
            state["yielded"] += 1
        assert k == state["yielded"] - 1
    assert state["started"] == 200 and 1 <= state["most"] <= 3


def test_ordered_stops_early_and_raises_work_errors():
    """Leaving after 3 results starts at most 3 + window works; an error in a work is raised
    at its turn."""
    started = []
    for k in ordered(lambda k: started.append(k) or k, 1000, workers=2, window=4):
        if k == 2:
            break
    assert len(started) <= 3 + 4

    def failing(k):
        if k == 5:
            raise RuntimeError("work 5 failed")
        return k

    got = []
    with pytest.raises(RuntimeError, match="work 5 failed"):
        for k in ordered(failing, 10, workers=3):
            got.append(k)
    assert got == [0, 1, 2, 3, 4]


def test_a_swapped_map_is_picked_up_by_both_paths():
    """When the handle's function is swapped (as the background build does; here for the map of
    a function that doubles the first output), the next call and the next in-place rows() both
    evaluate the new map: PerThread rebinds the copying buffer and the raw one."""
    q, s = ca.SX.sym("q", 3), ca.SX.sym("s")
    f = MappedFunction(_column_function(), chunk=4, compiled=False)
    Q, S = np.arange(24.0).reshape(8, 3) / 10, np.ones((8, 1))
    e1, _ = _expected_f(Q, S)
    np.testing.assert_allclose(f(Q[:3], S[:3])[0], e1[:3], rtol=1e-14)
    np.testing.assert_allclose(f.rows(Q, S)[0], e1, rtol=1e-14)
    doubled = ca.Function(
        "f2", [q, s], [2 * s * ca.vertcat(ca.sin(q[0]), q[1] * q[2]), ca.horzcat(q, 2 * q).T]
    )
    f.handle._settle(doubled.map(4, "serial"), CompileInfo(True, "test swap"))
    np.testing.assert_allclose(f(Q[:3], S[:3])[0], 2 * e1[:3], rtol=1e-14)
    np.testing.assert_allclose(f.rows(Q, S)[0], 2 * e1, rtol=1e-14)
    assert f.function is f.handle.function and f.compile_info.detail == "test swap"
