"""Public names and argument checks."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit


def test_every_public_name_resolves():
    assert toolkit.__all__ == sorted(toolkit.__all__)
    for name in toolkit.__all__:
        assert getattr(toolkit, name) is not None


def test_errors_share_one_root_that_is_a_value_error():
    for cls in (toolkit.RobotFileError, toolkit.ProblemFileError, toolkit.InputError, toolkit.SolverError):
        assert issubclass(cls, toolkit.ToolkitError)
    assert issubclass(toolkit.ToolkitError, ValueError)


@pytest.mark.parametrize(
    "bad", [[0, 0], [0, 0, 0, 0], [0, None, 0], [0, float("inf"), 0], "000", [[0, 0, 0]], [True, 0, 0]]
)
def test_bad_q_raises_naming_q(phantom, bad):
    for call in (phantom.fk, phantom.position, phantom.jacobian, phantom.gravity, phantom.frames):
        with pytest.raises(toolkit.InputError, match="^q: "):
            call(bad)


def test_unknown_jacobian_method(phantom):
    with pytest.raises(toolkit.InputError, match="method"):
        phantom.jacobian([0, 0, 0], method="numeric")


def test_casadi_functions_are_public_and_named(phantom):
    f = phantom.casadi.jacobian
    assert f.name() == "jacobian" and f.name_in() == ["q"] and f.name_out() == ["J"]
    np.testing.assert_allclose(np.array(f([0.1, 0.2, 0.3])), phantom.jacobian([0.1, 0.2, 0.3]))
    for name in phantom.casadi.names:
        assert phantom.casadi[name].n_in() == 1
