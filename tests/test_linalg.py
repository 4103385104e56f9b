"""The compiled linear algebra of the steps (toolkit.linalg) against numpy's LAPACK."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from toolkit.linalg import singular_value_bounds, singular_value_range


@pytest.mark.parametrize("shape", [(4, 6), (6, 6), (6, 7), (7, 6), (5, 5)])
@pytest.mark.slow
def test_singular_value_bounds_hold_and_are_tight(shape):
    """ℓ ≤ σ_min and σ_max ≤ u on random matrices, near-rank-deficient ones among them (where the
    Gram matrix is conditioned to 1e6, the range the steps use it in); ℓ within m^(1/4) of
    σ_min (the Frobenius bound's worst case, m the smaller side)."""
    J = ca.SX.sym("J", *shape)
    bounds = ca.Function("bounds", [J], list(singular_value_bounds(J)))
    rng = np.random.default_rng(4)
    m = min(shape)
    for k in range(3000):
        A = rng.normal(size=shape) * rng.uniform(0.01, 2.0, size=(shape[0], 1))
        if k % 3 == 0:  # two nearly equal rows or columns
            A[-1] = A[-2] * (1 + 10 ** rng.uniform(-4, -1) * rng.normal())
        s = np.linalg.svd(A, compute_uv=False)
        lower, upper = (float(x) for x in bounds(A))
        assert upper >= s.max() * (1 - 1e-12)
        if s.min() ** 2 >= 1e-6 * np.sum(s**2):
            assert lower <= s.min() * (1 + 1e-9)
            assert lower >= s.min() / m**0.25 * (1 - 1e-9)


def test_a_singular_matrix_has_a_zero_floor():
    J = ca.SX.sym("J", 6, 6)
    bounds = ca.Function("bounds", [J], list(singular_value_bounds(J)))
    A = np.random.default_rng(1).normal(size=(6, 6))
    A[5] = 0.0
    assert float(bounds(A)[0]) == 0.0


@pytest.mark.slow
def test_singular_value_range_is_exact():
    J = ca.SX.sym("J", 6, 7)
    exact = ca.Function("range", [J], list(singular_value_range(J)))
    rng = np.random.default_rng(2)
    for _ in range(200):
        A = rng.normal(size=(6, 7))
        s = np.linalg.svd(A, compute_uv=False)
        np.testing.assert_allclose([float(x) for x in exact(A)], [s.min(), s.max()], rtol=1e-10)
