"""Checks of user-given arguments: length, type and finiteness, with the argument's name."""

from __future__ import annotations

import math
import numbers
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError

MAX_MAGNITUDE = 1e6
"""Largest magnitude of any number in a robot file, YAML or URDF (SI units): beyond it, the
squares and products of the models overflow or lose all precision; no small arm needs it."""
SHOWN_DIGITS = 24
"""Integers longer than this are named by their number of digits in messages, not printed."""


def shown(value: object) -> str:
    """``repr(value)`` for a message, an integer too long to print named by its size instead (a
    5,000-digit integer cannot even be turned into a string)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool) and value:
        digits = decimal_digits(abs(int(value)))
        if digits > SHOWN_DIGITS:
            return f"an integer of {digits:,} digits"
    return repr(value)


def decimal_digits(n: int) -> int:
    """The decimal digits of an integer n > 0, exactly, without writing it out (log10 rounds up
    at 10**k − 1 for large k): an estimate from its bit length, corrected by powers of 10."""
    digits = max(1, int(n.bit_length() * math.log10(2)))
    while 10**digits <= n:
        digits += 1
    while digits > 1 and 10 ** (digits - 1) > n:
        digits -= 1
    return digits


def beyond_floats(value: Any) -> bool:
    """Whether ``value`` (a real number) is beyond the range of a float (10**400, say)."""
    try:
        float(value)
    except OverflowError:
        return True
    return False


def is_file(path: Path) -> bool:
    """``path.is_file()``, False for a path the system cannot even look up (a name of 300
    characters: ENAMETOOLONG; a NUL), which pathlib raises on."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def exists(path: Path) -> bool:
    """``path.exists()``, False for a path the system cannot look up (see :func:`is_file`)."""
    try:
        return path.exists()
    except (OSError, ValueError):
        return False


def is_dir(path: Path) -> bool:
    """``path.is_dir()``, False for a path the system cannot look up (see :func:`is_file`)."""
    try:
        return path.is_dir()
    except (OSError, ValueError):
        return False


def name_problem(name: str) -> str | None:
    """What is wrong with a robot, joint, link or frame name, or None: it must be non-empty and
    printable (no NUL, newline or other control character: a name ends up in URDF, messages and
    terminals)."""
    if not name:
        return "must not be empty"
    bad = next((c for c in name if not c.isprintable()), None)
    if bad is not None:
        return f"must be printable characters only, got {name!r} (with {bad!r})"
    return None


def _floats(items: list, name: str) -> np.ndarray:
    """Real numbers as a float array; an integer beyond the floats (10**400) named by its entry."""
    try:
        return np.asarray(items, dtype=float)
    except OverflowError:
        k = next(k for k, item in enumerate(items) if beyond_floats(item))
        raise InputError(f"entry {k} is too large for a float: {shown(items[k])}", field=name) from None


def _refuse_other_length(value: object, length: int | None, name: str) -> None:
    """Refuse a flat list, tuple or array of another length than ``length``, from its length
    alone (without reading its entries); other values are left to the full checks."""
    if length is None:
        return
    if isinstance(value, np.ndarray):
        size = int(value.size) if value.ndim == 1 else None
    elif isinstance(value, (list, tuple)) and not (value and isinstance(value[0], (list, tuple, np.ndarray))):
        size = len(value)
    else:
        size = None
    if size is not None and size != length:
        raise InputError(f"expected {length} values, got {size}", field=name)


def as_vector(value: object, length: int | None, name: str, check_finite: bool = True) -> np.ndarray:
    """``value`` as a float vector of ``length`` finite entries.

    With ``check_finite=False`` a float64 numpy vector of the right length is returned as
    it is, unchecked for NaN: for hot paths that check their outputs instead.

    Raises:
        InputError: naming ``name`` when ``value`` is not a sequence of real numbers of
            that length, or holds NaN or an infinity.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.ndim == 1
        and (length is None or value.shape[0] == length)
        and (not check_finite or math.isfinite(sum(value.tolist()) if value.shape[0] <= 32 else value.sum()))
    ):
        return value  # the hot path: already a finite float vector of the right length
    if isinstance(value, (str, bytes)) or isinstance(value, bool):
        raise InputError(f"expected a vector of {length or 'some'} numbers, got {value!r}", field=name)
    _refuse_other_length(value, length, name)  # before copying 10⁷ entries to find out
    try:
        items = list(np.asarray(value, dtype=object).reshape(-1)) if not np.isscalar(value) else [value]
    except (TypeError, ValueError):
        raise InputError(f"expected a vector of numbers, got {value!r}", field=name) from None
    if np.isscalar(value) and length != 1:
        raise InputError(f"expected a vector of {length} numbers, got the scalar {value!r}", field=name)
    for k, item in enumerate(items):
        if isinstance(item, bool) or not isinstance(item, numbers.Real):
            raise InputError(f"entry {k} is not a number: {item!r}", field=name)
    array = _floats(items, name)
    given: Any = value  # any object numpy can read (asarray took it above)
    if np.ndim(given) > 1:
        raise InputError(f"expected a flat vector, got shape {np.shape(given)}", field=name)
    if length is not None and array.shape != (length,):
        raise InputError(f"expected {length} values, got {array.size}", field=name)
    if not np.all(np.isfinite(array)):
        bad = int(np.flatnonzero(~np.isfinite(array))[0])
        raise InputError(f"entry {bad} is not finite: {array[bad]}", field=name)
    return array


def unit_vector(v: np.ndarray) -> np.ndarray | None:
    """v / ‖v‖ for a finite vector v, or None when v is zero. v is scaled by its largest entry
    first, so that ‖v‖ neither overflows (entries of 1e200) nor underflows (1e-200)."""
    largest = float(np.max(np.abs(v))) if v.size else 0.0
    if largest == 0.0:
        return None
    scaled = v / largest
    return scaled / float(np.linalg.norm(scaled))


def as_positive(value: object, name: str, *, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (or ≥ 0)."""
    if type(value) is float and value > 0 and value != math.inf:
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"expected a number, got {value!r}", field=name)
    if beyond_floats(value):
        raise InputError(f"expected a finite number, got {shown(value)}", field=name)
    x = float(value)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise InputError(
            f"expected a finite number {'>=' if allow_zero else '>'} 0, got {value!r}", field=name
        )
    return x


def as_finite(value: object, name: str) -> float:
    """``value`` as a finite float, of any sign."""
    if type(value) is float and math.isfinite(value):
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"expected a number, got {value!r}", field=name)
    if beyond_floats(value) or not math.isfinite(float(value)):
        raise InputError(f"expected a finite number, got {shown(value)}", field=name)
    return float(value)


def as_count(value: object, name: str, *, minimum: int = 0, maximum: int) -> int:
    """``value`` as an int in ``[minimum, maximum]``: bounds on the work a caller may ask for."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(f"expected a whole number, got {value!r}", field=name)
    count = int(value)
    if count < minimum or count > maximum:
        got = f"{count:,}" if abs(count) < 10**SHOWN_DIGITS else shown(count)
        raise InputError(f"must be between {minimum} and {maximum:,}, got {got}", field=name)
    return count


def as_number_array(value: object, name: str, expected: str) -> np.ndarray:
    """``value`` as a float array, if it holds real numbers only (no strings, booleans, complex
    numbers or objects turned into floats); any shape, not checked for NaN.

    Raises:
        InputError: ``expected …`` naming ``name`` otherwise.
    """
    if isinstance(value, (str, bytes)):
        raise InputError(f"expected {expected}", field=name)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        raise InputError(f"expected {expected}", field=name) from None
    if array.dtype.kind == "O" and all(
        isinstance(x, numbers.Real) and not isinstance(x, bool) for x in array.flat
    ):  # Python integers beyond int64 (10**20), or beyond the floats (10**400)
        big = next((x for x in array.flat if beyond_floats(x)), None)
        if big is not None:
            raise InputError(f"expected {expected}; {shown(big)} is too large for a float", field=name)
        array = array.astype(float)
    if array.dtype.kind not in "iuf":
        raise InputError(f"expected {expected}", field=name)
    return array.astype(float)


RIGID_TOL = 1e-9
"""How far from a rotation (|Rᵀ R − I|, entries) the rotation part of a transform may be."""


def as_transform(value: object, name: str) -> np.ndarray:
    """``value`` as a 4 × 4 homogeneous transform of finite numbers: last row [0, 0, 0, 1], its
    rotation part a rotation (Rᵀ R = I to RIGID_TOL, det R > 0).

    Raises:
        InputError: naming ``name`` otherwise.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (4, 4) and _rigid(value):
        return value.copy()  # the hot path: the same checks in plain floats (a few µs, not 12)
    T = as_number_array(value, name, "a 4 × 4 homogeneous transform of finite numbers")
    if T.shape != (4, 4):
        raise InputError(f"expected a 4 × 4 homogeneous transform, got shape {T.shape}", field=name)
    if not np.all(np.isfinite(T)):
        raise InputError("expected a 4 × 4 homogeneous transform of finite numbers", field=name)
    if T[3].tolist() != [0.0, 0.0, 0.0, 1.0]:
        raise InputError(f"the last row must be [0, 0, 0, 1], got {T[3].tolist()}", field=name)
    R = T[:3, :3]
    if not (np.abs(R.T @ R - np.eye(3)).max() <= RIGID_TOL and np.linalg.det(R) > 0):
        raise InputError(
            f"the rotation part is not a rotation: Rᵀ R must be I and det R = +1 (to {RIGID_TOL:g})",
            field=name,
        )
    return T


def _rigid(T: np.ndarray) -> bool:
    """Whether the float 4 × 4 T passes :func:`as_transform`'s checks, in plain floats (False
    when unsure: the numpy checks then decide and say what is wrong)."""
    r0, r1, r2, last = T.tolist()
    if last != [0.0, 0.0, 0.0, 1.0] or not math.isfinite(sum(r0) + sum(r1) + sum(r2)):
        return False
    columns = [(r0[k], r1[k], r2[k]) for k in range(3)]
    for i in range(3):
        for j in range(i, 3):
            a, b = columns[i], columns[j]
            if not abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] - (i == j)) <= RIGID_TOL:
                return False
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = columns
    return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0) > 0
