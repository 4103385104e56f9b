"""Buffered CasADi evaluation and the per-thread and memo helpers (toolkit.fast): a buffered
call equals the function's own call, its arrays are reused, a compiled-function swap is
picked up, each thread gets its own value, and a memo builds once under concurrent gets."""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np
import pytest

from toolkit import cache
from toolkit.cache import CompiledFunction, CompileInfo
from toolkit.fast import BufferedFunction, Memo, PerThread, PerThreadFunction, function_buffer, rebind_all


def _function(name: str = "f", scale: float = 1.0) -> ca.Function:
    """f(X 3 × 2, y 2) = (scale · X y, sin X, Σ X + y₀)."""
    X, y = ca.SX.sym("X", 3, 2), ca.SX.sym("y", 2)
    return ca.Function(name, [X, y], [scale * (X @ y), ca.sin(X), ca.sum1(ca.sum2(X)) + y[0]])


def _own(function: ca.Function, *args) -> list[np.ndarray]:
    return [np.array(v) for v in function(*args)]


def test_buffered_call_equals_the_functions_own_evaluation():
    """On 50 random inputs, every output (a column, a matrix, a scalar) equals CasADi's call."""
    f = _function()
    buffered = BufferedFunction(f)
    rng = np.random.default_rng(0)
    for _ in range(50):
        X, y = rng.normal(size=(3, 2)), rng.normal(size=2)
        got = buffered(X, y)
        for mine, theirs in zip(got, _own(f, X, y)):
            np.testing.assert_array_equal(mine, theirs.reshape(mine.shape))
        np.testing.assert_allclose(got[0].ravel(), X @ y, rtol=1e-15)
        np.testing.assert_allclose(got[1], np.sin(X), rtol=1e-15)


def test_outputs_are_the_same_arrays_and_column_major():
    """A call writes into the preallocated arrays (no new ones); matrices are stored
    column-major, so ``flat_inputs`` takes a matrix's columns one after the other."""
    f = _function()
    buffered = BufferedFunction(f)
    outputs, arrays = buffered.outputs, [id(a) for a in buffered.outputs]
    assert buffered(np.ones((3, 2)), np.zeros(2)) is outputs
    assert [id(a) for a in buffered.outputs] == arrays
    assert buffered.inputs[0].shape == (3, 2) and buffered.outputs[1].shape == (3, 2)
    X = np.arange(6.0).reshape(3, 2)
    buffered.flat_inputs[0][:] = X.ravel(order="F")
    buffered.flat_inputs[1][:] = [1.0, -1.0]
    buffered.evaluate()
    np.testing.assert_allclose(buffered.outputs[0].ravel(), X @ [1.0, -1.0])
    np.testing.assert_allclose(buffered.outputs[2], [[X.sum() + 1.0]])
    np.testing.assert_array_equal(buffered.flat_outputs[1], np.sin(X).ravel(order="F"))


def test_inputs_of_shares_the_input_arrays():
    """A second function on the same inputs reads what the first was given: one write serves
    both. Inputs of other shapes are refused."""
    f, g = _function("f"), _function("g", scale=-2.0)
    first = BufferedFunction(f)
    second = BufferedFunction(g, inputs_of=first)
    assert second.inputs is first.inputs
    X, y = np.arange(6.0).reshape(3, 2), np.array([0.5, 2.0])
    first(X, y)
    second.evaluate()
    np.testing.assert_allclose(second.outputs[0].ravel(), -2.0 * X @ y)
    z = ca.SX.sym("z", 4)
    with pytest.raises(ValueError, match=r"h: inputs \[\(4, 1\)\] differ from f's"):
        BufferedFunction(ca.Function("h", [z], [z]), inputs_of=first)


def test_sparse_outputs_are_refused():
    x = ca.SX.sym("x", 3)
    with pytest.raises(ValueError, match="output D of diag must be dense"):
        BufferedFunction(ca.Function("diag", [x], [ca.diag(x)], ["x"], ["D"]))


def test_function_buffer_evaluates_into_the_bound_arrays():
    f = _function()
    buffer, trigger = function_buffer(f)
    X, y = np.ones(6), np.array([2.0, 3.0])
    out = [np.zeros(3), np.zeros(6), np.zeros(1)]
    buffer.set_arg(0, memoryview(X))
    buffer.set_arg(1, memoryview(y))
    for i, array in enumerate(out):
        buffer.set_res(i, memoryview(array))
    trigger()
    np.testing.assert_allclose(out[0], [5.0, 5.0, 5.0])
    np.testing.assert_allclose(out[2], [8.0])


def _handle(function: ca.Function) -> CompiledFunction:
    """A compiled-function handle still "compiling" (no C compiler run: the swap below gives it
    a second real CasADi function, as the background build would)."""
    return CompiledFunction(function, CompileInfo(False, "compiling in the background"))


def test_rebind_moves_to_the_swapped_function_on_the_same_arrays():
    """Before the swap the handle's function is evaluated; rebind is then a no-op (False).
    After it, rebind says True once, keeps the input and output arrays, and evaluates the new
    function."""
    f, g = _function("f"), _function("g", scale=3.0)
    handle = _handle(f)
    buffered = BufferedFunction(handle)
    X, y = np.arange(6.0).reshape(3, 2), np.array([1.0, 2.0])
    np.testing.assert_allclose(buffered(X, y)[0].ravel(), X @ y)
    assert buffered.rebind() is False
    inputs, outputs = buffered.inputs, buffered.outputs
    handle._settle(g, CompileInfo(True, "test swap"))
    assert buffered.rebind() is True and buffered.rebind() is False
    assert buffered.inputs is inputs and buffered.outputs is outputs
    buffered.evaluate()
    np.testing.assert_allclose(buffered.outputs[0].ravel(), 3.0 * X @ y)
    assert BufferedFunction(f).rebind() is False  # a plain function has nothing to move to


def test_rebind_all_reaches_one_level_of_attributes():
    f, g = _function("f"), _function("g", scale=-1.0)
    handle = _handle(f)

    class Workspace:
        def __init__(self) -> None:
            self.a, self.b, self.other = BufferedFunction(handle), BufferedFunction(handle), 3

    workspace = Workspace()
    handle._settle(g, CompileInfo(True, "test swap"))
    rebind_all(workspace)
    for buffered in (workspace.a, workspace.b):
        np.testing.assert_allclose(buffered(np.ones((3, 2)), np.ones(2))[0].ravel(), [-2.0] * 3)
    single = BufferedFunction(_handle(f))
    rebind_all(single)  # has rebind itself: called, nothing swapped
    assert single.function is f


def test_per_thread_gives_each_thread_its_own_value():
    """Four threads at once (a barrier) and the main thread: five values, each made once by its
    thread and returned again on that thread's next gets."""
    made = []
    lock = threading.Lock()

    def factory():
        value = object()
        with lock:
            made.append((threading.get_ident(), value))
        return value

    shared = PerThread(factory)
    barrier = threading.Barrier(4)
    seen = {}

    def worker():
        barrier.wait()
        first = shared.get()
        assert all(shared.get() is first for _ in range(100))
        seen[threading.get_ident()] = first

    threads = [threading.Thread(target=worker) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    mine = shared.get()
    assert shared.get() is mine
    assert len(made) == 5 and len({id(v) for _, v in made}) == 5
    assert dict(made)[threading.get_ident()] is mine
    assert all(dict(made)[ident] is value for ident, value in seen.items())


def test_per_thread_function_answers_each_thread_its_own_inputs():
    """Four threads evaluate the one shared function 500 times each on their own inputs: each
    always reads its own answer (no thread sees another's intermediate results)."""
    f = _function()
    shared = PerThreadFunction(f)
    assert shared.function is f
    errors = []

    def worker(k: int):
        X, y = np.full((3, 2), float(k)), np.array([1.0, float(k)])
        expected = X @ y
        for _ in range(500):
            out = shared.get()(X, y)[0].ravel()
            if not np.array_equal(out, expected):
                errors.append((k, out))

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(1, 5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


def test_per_thread_picks_up_a_swap_at_the_next_get():
    """After a handle's swap (the process's epoch moves), the thread's next get rebinds its
    buffered function to the new code; the property ``function`` says which one runs."""
    f, g = _function("f"), _function("g", scale=5.0)
    handle = _handle(f)
    shared = PerThreadFunction(handle)
    X, y = np.ones((3, 2)), np.array([1.0, 1.0])
    np.testing.assert_allclose(shared.get()(X, y)[0].ravel(), [2.0] * 3)
    assert shared.function is f
    before = cache.epoch()
    handle._settle(g, CompileInfo(True, "test swap"))
    assert cache.epoch() == before + 1
    assert shared.function is g
    np.testing.assert_allclose(shared.get()(X, y)[0].ravel(), [10.0] * 3)


def test_memo_builds_once_under_concurrent_gets():
    """Eight threads ask for one key at once (a barrier; the build waits a little so that the
    others pile up on it): one build, and all eight get the same object; a later get too."""
    memo = Memo()
    builds = []
    barrier = threading.Barrier(8)
    results = []

    def factory():
        builds.append(1)
        threading.Event().wait(0.05)  # keep the build going while the others arrive
        return object()

    def worker():
        barrier.wait()
        results.append(memo.get("engine", factory))

    threads = [threading.Thread(target=worker) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(builds) == 1
    assert len(results) == 8 and all(r is results[0] for r in results)
    assert memo.get("engine", factory) is results[0] and len(builds) == 1


def test_memo_builds_different_keys_in_parallel():
    """The build of key A waits for the build of key B to start: were builds of different keys
    serialised, A would time out before B began (an order, not a time, is asserted)."""
    memo = Memo()
    b_started = threading.Event()
    saw = []

    def build_a():
        saw.append(b_started.wait(10.0))
        return "a"

    def build_b():
        b_started.set()
        return "b"

    ta = threading.Thread(target=lambda: memo.get("A", build_a))
    ta.start()
    while not memo._locks.get("A"):  # A's build has begun (its lock exists)
        threading.Event().wait(0.001)
    assert memo.get("B", build_b) == "b"
    ta.join()
    assert saw == [True]
    assert memo.get("A", build_b) == "a"  # built once: the factory is not called again
