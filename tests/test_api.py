"""Public names and argument checks."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit


def test_every_public_name_resolves():
    assert toolkit.__all__ == sorted(toolkit.__all__)
    for name in toolkit.__all__:
        assert getattr(toolkit, name) is not None


def test_the_sheets_simulations_live_in_haptics_only():
    """The force servo's names are not at the top level any more (0.x: removed, not aliased)."""
    from toolkit import haptics

    for name in ("ForceServo", "Hand", "MotorModel", "VirtualWall", "simulate_wall", "sweep_wall_stiffness"):
        assert name not in toolkit.__all__ and not hasattr(toolkit, name)
    for name in ("ForceServo", "MotorModel", "simulate_wall", "stiffness_sweep", "UserHand", "Plane"):
        assert name in haptics.__all__
    assert not hasattr(haptics, "Hand") and not hasattr(haptics, "sweep_wall_stiffness")


def test_haptics_and_batch_name_no_two_things_alike():
    """A name both subpackages export is one object (there were two ``capability_map``)."""
    from toolkit import batch, haptics

    assert all(getattr(haptics, n) is getattr(batch, n) for n in set(haptics.__all__) & set(batch.__all__))
    assert batch.capability_map.__module__ == "toolkit.batch.capability"
    assert not hasattr(haptics, "capability_map") and callable(haptics.capability_slice)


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


@pytest.mark.slow
def test_import_toolkit_is_light():
    """``import toolkit`` loads none of the heavy optional parts (checked in a new process):
    they come on first use of the names that need them."""
    import subprocess
    import sys

    heavy = ("sympy", "matplotlib", "meshcat", "dask", "distributed", "pydantic", "pinocchio", "scipy")
    heavy += ("coal",)
    code = (
        "import sys, toolkit; "
        f"print([m for m in {heavy!r} if m in sys.modules]); "
        "toolkit.load_robot('phantom').pinocchio(); toolkit.singular_set; toolkit.haptics.HapticLoop; "
        "print(sorted(m for m in ('sympy', 'pydantic', 'pinocchio') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    before, after = done.stdout.strip().splitlines()
    assert before == "[]", f"import toolkit loaded {before}"
    assert after == "['pinocchio', 'pydantic', 'sympy']"  # and they do come when asked for


@pytest.mark.slow
def test_each_entry_module_imports_on_its_own():
    """Each module a user may import first does so in a new interpreter (no import cycle that only
    the package's own import order hides)."""
    import subprocess
    import sys

    modules = [
        "toolkit.haptics.servo", "toolkit.haptics", "toolkit.haptics.device", "toolkit.progress",
        "toolkit.problem", "toolkit.batch", "toolkit.cli", "toolkit.singular_sets",
        "toolkit.viz.scene", "toolkit.viz.robot_drawing", "toolkit.viz.problem_scenes",
        "toolkit.viz.screenshot", "toolkit.viz.report", "toolkit.viz.plots", "toolkit.viz.geometry_draw",
        "toolkit.viz.haptics_draw",
        "toolkit.consistency", "toolkit.forces", "toolkit.ik", "toolkit.ik.solve", "toolkit.statics.compiled",
        "toolkit.geometry", "toolkit.geometry.scene", "toolkit.ik.avoidance",
    ]  # fmt: skip
    code = (
        "import os, sys\n"
        "for name in sys.argv[1:]:\n"
        "    pid = os.fork()\n"
        "    if pid == 0:\n"
        "        import importlib\n"
        "        try:\n"
        "            importlib.import_module(name)\n"
        "        except Exception as exc:\n"
        "            print(name, repr(exc)); os._exit(1)\n"
        "        os._exit(0)\n"
        "    if os.waitpid(pid, 0)[1]:\n"
        "        sys.exit(1)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, *modules], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
