"""Reading robot and problem YAML within bounds (toolkit.yamlio): round trips through PyYAML's
own dumper, each bound at its edge (accepted) and past it (refused), and each kind of bad file
refused with the file, the line or the field named."""

from __future__ import annotations

import random

import pytest
import yaml

from toolkit.errors import ProblemFileError, RobotFileError
from toolkit.yamlio import MAX_ALIASES, MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES, load_yaml


def _write(tmp_path, text: str, name: str = "file.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _load_error(path, error=RobotFileError):
    with pytest.raises(error) as caught:
        load_yaml(path, error)
    assert caught.value.file == str(path)
    assert str(caught.value).startswith(str(path) + ": ")
    return caught.value


def _random_value(rng: random.Random, depth: int):
    kind = rng.randrange(8 if depth < 5 else 6)
    if kind == 0:
        return rng.uniform(-1e6, 1e6)
    if kind == 1:
        return rng.randrange(-(10**12), 10**12)
    if kind == 2:
        return "".join(rng.choice("abc xyz:#-'\"é→\n") for _ in range(rng.randrange(12)))
    if kind == 3:
        return rng.choice([True, False, None])
    if kind in (4, 5):
        return rng.choice([1e-300, -0.0, 1.5e300, 0.1, 2**53 + 1])
    if kind == 6:
        return [_random_value(rng, depth + 1) for _ in range(rng.randrange(5))]
    return {f"k{i}_{rng.randrange(100)}": _random_value(rng, depth + 1) for i in range(rng.randrange(5))}


@pytest.mark.parametrize("seed", range(20))
def test_round_trip_of_random_documents(tmp_path, seed):
    """What PyYAML's safe dumper writes (block and flow style) loads back equal."""
    rng = random.Random(seed)
    data = {
        "name": f"robot {seed}",
        "values": _random_value(rng, 0),
        "rows": [_random_value(rng, 1) for _ in range(4)],
    }
    for flow in (False, True):
        path = _write(tmp_path, yaml.safe_dump(data, default_flow_style=flow, allow_unicode=True))
        assert load_yaml(path, RobotFileError) == data


def test_a_robot_like_file_and_an_empty_one(tmp_path):
    text = "name: arm\njoints:\n  - {type: revolute, d: 0.1, a: L1, alpha: pi/2}\n  - type: prismatic\n"
    assert load_yaml(_write(tmp_path, text), RobotFileError) == {
        "name": "arm",
        "joints": [{"type": "revolute", "d": 0.1, "a": "L1", "alpha": "pi/2"}, {"type": "prismatic"}],
    }
    assert load_yaml(_write(tmp_path, "", "empty.yaml"), RobotFileError) is None


def test_the_error_class_is_the_callers(tmp_path):
    path = _write(tmp_path, "a: [1\n")
    _load_error(path, ProblemFileError)
    _load_error(path, RobotFileError)


def test_missing_and_undecodable_files(tmp_path):
    assert "cannot read" in _load_error(tmp_path / "absent.yaml").message
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\xe9\n".encode("latin-1"))
    assert "cannot read" in _load_error(path).message


def test_file_size_bound(tmp_path):
    """A file of exactly MAX_FILE_BYTES loads (a comment padding it); one byte more is refused
    with its size."""
    head = "a: 1\n#"
    path = _write(tmp_path, head + "x" * (MAX_FILE_BYTES - len(head) - 1) + "\n")
    assert path.stat().st_size == MAX_FILE_BYTES
    assert load_yaml(path, RobotFileError) == {"a": 1}
    path = _write(tmp_path, head + "x" * (MAX_FILE_BYTES - len(head)) + "\n")
    assert f"file too large ({MAX_FILE_BYTES + 1:,} bytes" in _load_error(path).message


def test_depth_bound(tmp_path):
    """A scalar inside k nested lists is k + 1 nodes deep: k = MAX_DEPTH − 1 loads, k = MAX_DEPTH
    is refused."""
    k = MAX_DEPTH - 1
    path = _write(tmp_path, "[" * k + "1" + "]" * k)
    value = load_yaml(path, RobotFileError)
    for _ in range(k):
        (value,) = value
    assert value == 1
    k = MAX_DEPTH
    error = _load_error(_write(tmp_path, "[" * k + "1" + "]" * k))
    assert error.message == f"refused: nested deeper than {MAX_DEPTH} levels"


def test_alias_bound(tmp_path):
    """MAX_ALIASES aliases load (each a copy of its anchor); one more is refused."""
    text = "base: &b {x: 1}\nuses:\n" + "  - *b\n" * MAX_ALIASES
    data = load_yaml(_write(tmp_path, text), RobotFileError)
    assert len(data["uses"]) == MAX_ALIASES and all(u == {"x": 1} for u in data["uses"])
    error = _load_error(_write(tmp_path, text + "  - *b\n"))
    assert error.message == f"refused: more than {MAX_ALIASES} YAML aliases"


def test_a_billion_laughs_is_refused(tmp_path):
    """Nine levels of ten aliases each (10⁹ values, 1 kB of YAML): refused by the node count."""
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    path = _write(tmp_path, "\n".join(lines) + "\n")
    assert path.stat().st_size < 1000
    error = _load_error(path)
    assert error.message == f"refused: more than {MAX_NODES:,} values once its aliases are expanded"


def test_node_count_bound_counts_aliases_as_copies(tmp_path):
    """A list of 4 aliases of a list of 30,000 numbers is 120,000 values: refused; of 20,000,
    80,000 values: loaded."""
    for n, refused in ((30_000, True), (20_000, False)):
        text = "a: &a [" + ", ".join(["1"] * n) + "]\nb: [*a, *a, *a]\n"
        path = _write(tmp_path, text, f"nodes{n}.yaml")
        if refused:
            assert "more than 100,000 values" in _load_error(path).message
        else:
            assert len(load_yaml(path, RobotFileError)["b"][2]) == n


@pytest.mark.parametrize(
    ("text", "line", "problem"),
    [
        ("a:\n\tb: 1\n", 2, "found character '\\t' that cannot start any token"),
        ("a: 1\nb: [1, 2\nc: 3\n", 3, "expected ',' or ']'"),
        ("a: 1\n  b: 2\n", 2, "mapping values are not allowed here"),
        ("a: 1\nb: 'x' \x07\n", 2, "the character #x0007 is not allowed"),
        ("a: 1\nb: 2\n\nc: *missing\n", 4, "found undefined alias"),
    ],
)
def test_syntax_errors_name_the_line(tmp_path, text, line, problem):
    error = _load_error(_write(tmp_path, text))
    assert error.field == f"line {line}"
    assert error.message.startswith("not valid YAML: ") and problem in error.message
    assert "\n" not in str(error)  # one line


def test_values_yaml_cannot_build_name_their_field_and_line(tmp_path):
    """An impossible date, at joints[2].limits.lower on line 5, and through an alias (the
    anchor's path and line)."""
    text = "joints:\n  - {}\n  - {}\n  - limits:\n      lower: 2001-13-45\n"
    error = _load_error(_write(tmp_path, text))
    assert error.field == "joints[2].limits.lower"
    assert error.message.startswith("cannot read '2001-13-45'") and error.message.endswith("(line 5)")
    error = _load_error(_write(tmp_path, "x: 1\nanchor: &A 2001-13-45\ny: *A\n"))
    assert error.field == "anchor" and error.message.endswith("(line 2)")


def test_integers_beyond_floats_are_refused_with_their_digits(tmp_path):
    """10³⁰⁸ − 1 (308 digits) fits a float and loads as that integer; 400 and 5,000 digits do
    not and are refused at their field and line."""
    assert load_yaml(_write(tmp_path, "a: " + "9" * 308 + "\n"), RobotFileError) == {"a": 10**308 - 1}
    error = _load_error(_write(tmp_path, "a:\n  b: -" + "9" * 400 + "\n"))
    assert error.field == "a.b"
    assert (
        error.message == "an integer of 400 digits is beyond the range of a float (about ±1.8e308) (line 2)"
    )
    error = _load_error(_write(tmp_path, "a: " + "9" * 5000 + "\n"))
    assert "5,000 digits" in error.message


def test_duplicate_keys_are_refused_with_their_line(tmp_path):
    error = _load_error(_write(tmp_path, "name: arm\njoints: []\nname: other\n"))
    assert "name" in error.message and "line 3" in str(error)


def test_merge_keys_and_their_overrides_are_no_duplicates(tmp_path):
    """A mapping that merges an anchor (``<<``) and overrides one of its keys is valid YAML,
    however deep the anchor sits (the check runs before the merge is flattened)."""
    text = "root: &root {x: 0}\na:\n  inner: &base\n    <<: *root\n    x: 1\nb:\n  <<: *base\n"
    assert load_yaml(_write(tmp_path, text), RobotFileError) == {
        "root": {"x": 0},
        "a": {"inner": {"x": 1}},
        "b": {"x": 1},
    }


@pytest.mark.parametrize(
    ("text", "duplicate"),
    [
        ("1: a\n1.0: b\n", True),
        ("on: a\ntrue: b\n", True),
        ("1: a\n'1': b\n", False),
        ("~: a\nnull: b\n", True),
    ],
)
def test_keys_are_compared_by_their_value(tmp_path, text, duplicate):
    path = _write(tmp_path, text)
    if duplicate:
        with pytest.raises(RobotFileError, match="duplicate key"):
            load_yaml(path, RobotFileError)
    else:
        assert len(load_yaml(path, RobotFileError)) == 2
