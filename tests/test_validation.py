"""Checks of user-given arguments (toolkit.validation): what each accepts (equal to numpy's own
conversion), what each refuses (an InputError naming the argument and the fault), and that the
hot paths agree with the full checks."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from toolkit import InputError
from toolkit.validation import (
    RIGID_TOL,
    SHOWN_DIGITS,
    as_count,
    as_finite,
    as_number_array,
    as_positive,
    as_transform,
    as_vector,
    beyond_floats,
    exists,
    is_dir,
    is_file,
    name_problem,
    shown,
    unit_vector,
)


def _refused(call, *args, field: str, match: str, **kwargs) -> InputError:
    with pytest.raises(InputError, match=match) as error:
        call(*args, **kwargs)
    assert error.value.field == field
    return error.value


# -- messages and numbers ------------------------------------------------------------------


def test_shown_prints_short_values_and_sizes_long_integers():
    assert shown(12345) == "12345" and shown(-7) == "-7" and shown(0) == "0" and shown(True) == "True"
    assert shown("x") == "'x'" and shown(1.5) == "1.5"
    assert shown(10**40) == "an integer of 41 digits"
    assert shown(-(10**5000)) == "an integer of 5,001 digits"


def test_shown_counts_the_digits_of_nines():
    assert shown(10**30 - 1) == "an integer of 30 digits"
    assert shown(10**SHOWN_DIGITS - 1) == repr(10**SHOWN_DIGITS - 1)


def test_beyond_floats():
    assert beyond_floats(10**309) and beyond_floats(-(10**400))
    assert not beyond_floats(10**308) and not beyond_floats(math.inf) and not beyond_floats(1e308)


def test_name_problem():
    assert name_problem("shoulder_pan") is None and name_problem("épaule 1") is None
    assert name_problem("") == "must not be empty"
    for bad in ("a\nb", "a\x00b", "a\tb", "\x1b[31m"):
        assert "must be printable characters only" in name_problem(bad)


def test_path_checks_are_false_for_unreachable_paths(tmp_path):
    """A NUL or a 300-character name makes pathlib raise: the checks say False instead."""
    f = tmp_path / "f.txt"
    f.write_text("x")
    assert is_file(f) and exists(f) and not is_dir(f) and is_dir(tmp_path)
    for odd in (tmp_path / "a\x00b", tmp_path / ("x" * 300), tmp_path / "missing"):
        assert not is_file(odd) and not exists(odd) and not is_dir(odd)


# -- vectors -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value",
    [
        [1, 2, 3],
        (1.5, -2, 0),
        np.array([1, 2, 3]),
        np.array([1.0, 2.0, 3.0], dtype=np.float32),
        [Fraction(1, 3), 2, 3],
    ],
)
def test_as_vector_accepts_real_sequences(value):
    v = as_vector(value, 3, "x")
    assert v.dtype == np.float64 and v.shape == (3,)
    np.testing.assert_array_equal(v, np.asarray([float(a) for a in value]))


def test_as_vector_hot_path_returns_the_array_itself_and_agrees_with_the_full_check():
    """A finite float64 vector is returned as it is; entries whose sum overflows (1e308 twice)
    are finite and still accepted by the full check; any length with ``length=None``."""
    a = np.array([1.0, 2.0, 3.0])
    assert as_vector(a, 3, "x") is a
    big = np.array([1e308, 1e308, -1e308])
    np.testing.assert_array_equal(as_vector(big, 3, "x"), big)
    np.testing.assert_array_equal(as_vector(np.arange(40.0), None, "x"), np.arange(40.0))
    nan = np.array([1.0, np.nan])
    assert as_vector(nan, 2, "x", check_finite=False) is nan


def test_as_vector_scalars_only_for_length_one():
    np.testing.assert_array_equal(as_vector(3, 1, "x"), [3.0])
    np.testing.assert_array_equal(as_vector(np.array(2.5), 1, "x"), [2.5])
    _refused(as_vector, 3.0, 3, "x", field="x", match="expected a vector of 3 numbers, got the scalar 3.0")


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ("abc", "expected a vector of 3 numbers, got 'abc'"),
        (b"abc", "expected a vector of 3 numbers"),
        (True, "expected a vector of 3 numbers, got True"),
        ([1, 2], "expected 3 values, got 2"),
        (np.zeros(4), "expected 3 values, got 4"),
        ([1, "2", 3], "entry 1 is not a number: '2'"),
        ([1, True, 3], "entry 1 is not a number: True"),
        ([1, 2, 1j], "entry 2 is not a number"),
        ([1, None, 3], "entry 1 is not a number: None"),
        ([1, 2, math.nan], "entry 2 is not finite: nan"),
        (np.array([1.0, -np.inf, 0.0]), "entry 1 is not finite: -inf"),
        ([[1, 2, 3]], r"expected a flat vector, got shape \(1, 3\)"),
        (np.zeros((3, 1)), r"expected a flat vector, got shape \(3, 1\)"),
        ([1, 10**400, 3], "entry 1 is too large for a float: an integer of 401 digits"),
        ({"a": 1}, "entry 0 is not a number"),
    ],
)
def test_as_vector_refusals_name_the_argument_and_the_fault(value, match):
    _refused(as_vector, value, 3, "target", field="target", match=match)


def test_as_vector_refuses_a_long_list_by_its_length():
    """Ten million entries for a 3-vector: refused from the length (the message says it)."""
    _refused(as_vector, [0.0] * 10_000_000, 3, "q", field="q", match="expected 3 values, got 10000000")


def test_unit_vector_against_numpy_and_at_the_float_extremes():
    rng = np.random.default_rng(0)
    for _ in range(20):
        v = rng.normal(size=3)
        np.testing.assert_allclose(unit_vector(v), v / np.linalg.norm(v), rtol=1e-15)
    np.testing.assert_allclose(unit_vector(np.array([3e200, 4e200, 0.0])), [0.6, 0.8, 0.0], rtol=1e-15)
    np.testing.assert_allclose(unit_vector(np.array([0.0, -3e-200, 4e-200])), [0.0, -0.6, 0.8], rtol=1e-15)
    assert unit_vector(np.zeros(3)) is None and unit_vector(np.zeros(0)) is None


# -- scalars -------------------------------------------------------------------------------


def test_as_positive_and_as_finite_accept_real_numbers():
    assert as_positive(2, "k") == 2.0 and type(as_positive(2, "k")) is float
    assert as_positive(np.float32(0.5), "k") == 0.5
    assert as_positive(Fraction(1, 4), "k") == 0.25
    assert as_positive(0, "k", allow_zero=True) == 0.0
    assert as_finite(-3, "x") == -3.0 and as_finite(np.int64(7), "x") == 7.0 and as_finite(0.0, "x") == 0.0


@pytest.mark.parametrize(
    ("value", "kwargs", "match"),
    [
        (0, {}, "expected a finite number > 0, got 0"),
        (-1.0, {"allow_zero": True}, "expected a finite number >= 0, got -1.0"),
        (math.inf, {}, "expected a finite number > 0, got inf"),
        (math.nan, {}, "expected a finite number > 0, got nan"),
        (True, {}, "expected a number, got True"),
        ("1", {}, "expected a number, got '1'"),
        (None, {}, "expected a number, got None"),
        (1 + 0j, {}, "expected a number"),
        (10**400, {}, "expected a finite number, got an integer of 401 digits"),
    ],
)
def test_as_positive_refusals(value, kwargs, match):
    _refused(as_positive, value, "stiffness", field="stiffness", match=match, **kwargs)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (math.inf, "expected a finite number, got inf"),
        (np.float64(-np.inf), "expected a finite number"),
        (math.nan, "expected a finite number, got nan"),
        (False, "expected a number, got False"),
        ([1.0], r"expected a number, got \[1.0\]"),
        (-(10**400), "an integer of 401 digits"),
    ],
)
def test_as_finite_refusals(value, match):
    _refused(as_finite, value, "offset", field="offset", match=match)


def test_as_count():
    assert as_count(5, "n", maximum=10) == 5 and type(as_count(np.int64(3), "n", maximum=10)) is int
    assert as_count(1, "n", minimum=1, maximum=1) == 1
    _refused(as_count, 0, "n", minimum=1, maximum=10, field="n", match="must be between 1 and 10, got 0")
    _refused(
        as_count, 20_000, "n", maximum=10_000, field="n", match="must be between 0 and 10,000, got 20,000"
    )
    _refused(as_count, 10**40, "n", maximum=10, field="n", match="got an integer of 41 digits")
    for bad in (2.0, True, "3", None):
        _refused(as_count, bad, "n", maximum=10, field="n", match="expected a whole number")


# -- arrays and transforms -------------------------------------------------------------------


def test_as_number_array():
    np.testing.assert_array_equal(as_number_array([[1, 2], [3, 4]], "a", "2 × 2"), [[1.0, 2.0], [3.0, 4.0]])
    big = as_number_array([1, 2**70], "a", "numbers")  # beyond int64: an object array of ints
    assert big.dtype == np.float64 and big[1] == float(2**70)
    assert np.isnan(as_number_array([np.nan], "a", "numbers")[0])  # NaN is left to the caller
    for bad in ("12", [True, False], [1j], [1, "a"], [[1, 2], [3]], [None]):
        _refused(
            as_number_array, bad, "points", "(k, 3) points", field="points", match=r"expected \(k, 3\) points"
        )
    _refused(
        as_number_array,
        [1, 10**400],
        "a",
        "numbers",
        field="a",
        match="an integer of 401 digits is too large",
    )


def _transform(rotation: np.ndarray, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation, p
    return T


def test_as_transform_accepts_rigid_motions_by_either_path():
    """Random rotations (scipy's), as float64 (the hot path, a copy) and as nested lists (the
    full checks): the same matrix back."""
    for k, R in enumerate(Rotation.random(20, random_state=1).as_matrix()):
        T = _transform(R, [k, -1.0, 0.5])
        out = as_transform(T, "pose")
        np.testing.assert_array_equal(out, T)
        assert out is not T
        np.testing.assert_array_equal(as_transform(T.tolist(), "pose"), T)


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda T: T[:3], r"expected a 4 × 4 homogeneous transform, got shape \(3, 4\)"),
        (lambda T: np.where(np.eye(4, dtype=bool), np.nan, T), "of finite numbers"),
        (
            lambda T: T + np.diag([0, 0, 0, 1.0]),
            r"the last row must be \[0, 0, 0, 1\], got \[0.0, 0.0, 0.0, 2.0\]",
        ),
        (lambda T: T @ np.diag([1, 1, -1, 1.0]), "the rotation part is not a rotation"),  # a reflection
        (lambda T: T @ np.diag([1, 1, 1 + 1e-6, 1.0]), "the rotation part is not a rotation"),  # a stretch
        (lambda T: "eye", "expected a 4 × 4 homogeneous transform of finite numbers"),
    ],
)
def test_as_transform_refusals(build, match):
    T = _transform(Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_matrix(), [0.1, 0.2, 0.3])
    _refused(as_transform, build(T), "pose", field="pose", match=match)


def test_as_transform_tolerance_is_rigid_tol_on_both_paths():
    """A rotation off by a tenth of RIGID_TOL passes; by ten times, it is refused, whether a
    float64 array or a list."""
    R = Rotation.from_euler("z", 0.7).as_matrix()
    for scale, ok in ((1 + RIGID_TOL / 10, True), (1 + 10 * RIGID_TOL, False)):
        T = _transform(R @ np.diag([scale, 1.0, 1.0]), [0.0, 0.0, 0.0])
        for value in (T, T.tolist()):
            if ok:
                np.testing.assert_array_equal(as_transform(value, "pose"), T)
            else:
                _refused(as_transform, value, "pose", field="pose", match="not a rotation")
