"""The context a runner gets (the robot, the checked inputs and options, a resolver of
numbers that names the field on error) and the outcome it returns."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import ProblemFileError
from ...expressions import MATH_FUNCTIONS, ExpressionError, evaluate
from ...progress import Progress
from ...robot import Robot
from ...validation import unit_vector


@dataclass
class Context:
    robot: Robot
    inputs: Any
    """The file's ``inputs``, checked: the pydantic model of its kind (``toolkit.problem.schema``)."""
    options: Any
    """The file's ``options``, checked: the pydantic model of its kind."""
    file: str
    progress: Progress = lambda done, total: None
    """Called by long runners with (units done, units) of their own: the CLI's progress bar."""

    LIMIT_TOL = 1e-12
    """Slack on the joint limits [rad, m]: a limit written ``pi`` and a value written ``pi``."""

    def scalar(self, value: str | float, where: str) -> float:
        try:
            x = float(evaluate(value, self.robot.description.params, functions=MATH_FUNCTIONS))
        except (ExpressionError, ZeroDivisionError, OverflowError) as exc:
            raise ProblemFileError(str(exc), file=self.file, field=where, value=value) from None
        if not np.isfinite(x):
            raise ProblemFileError(f"must be finite, got {x}", file=self.file, field=where, value=value)
        return x

    def vector(self, values: Sequence[str | float], length: int | None, where: str) -> np.ndarray:
        if length is not None and len(values) != length:
            raise ProblemFileError(
                f"expected {length} values, got {len(values)}", file=self.file, field=where, value=values
            )
        return np.array([self.scalar(v, f"{where}[{k}]") for k, v in enumerate(values)])

    def unit(self, values: Sequence[str | float], where: str) -> np.ndarray:
        """A 3-vector, normalised; a zero vector is refused."""
        u = unit_vector(self.vector(values, 3, where))
        if u is None:
            raise ProblemFileError("must not be zero", file=self.file, field=where, value=values)
        return u

    def q(self, values: Sequence[str | float], where: str) -> np.ndarray:
        """A configuration, within the joint limits unless ``options.outside_limits``."""
        q = self.vector(values, self.robot.dof, where)
        if not getattr(self.options, "outside_limits", False):
            r = self.robot
            for k, name in enumerate(r.joint_names):
                if not r.lower[k] - self.LIMIT_TOL <= q[k] <= r.upper[k] + self.LIMIT_TOL:
                    raise ProblemFileError(
                        f"{name} = {q[k]:.6g} is outside its joint limits [{r.lower[k]:.6g}, "
                        f"{r.upper[k]:.6g}] of robot {r.name!r} (options: {{outside_limits: true}} "
                        "runs it anyway)",
                        file=self.file,
                        field=f"{where}[{k}]",
                        value=values[k],
                    )
        return q

    def bind(self, names: list[str], values: Iterable[Any], what: str) -> dict[str, object]:
        """Variables for the checks' expressions; a name that is also a parameter is refused."""
        clash = sorted(set(names) & set(self.robot.params))
        if clash:
            raise ProblemFileError(
                f"{what} {clash} are also parameter names of robot {self.robot.name!r}: an expected "
                "value could not tell them apart",
                file=self.file,
                field="expect",
            )
        return dict(zip(names, values))

    def joint_variables(self, q: np.ndarray) -> dict[str, object]:
        """The joint names bound to q (floats, or arrays over servo ticks)."""
        q = np.asarray(q)
        return self.bind(self.robot.joint_names, [q[..., k] for k in range(self.robot.dof)], "joint names")


def effort_unit(robot: Robot) -> str:
    """Unit of the joint efforts: N·m, or N·m and N when some joints are prismatic."""
    return "N·m" if all(j.revolute for j in robot.description.joints) else "N·m (revolute), N (prismatic)"


def joint_unit(robot: Robot) -> str:
    return "rad" if all(j.revolute for j in robot.description.joints) else "rad (revolute), m (prismatic)"


@dataclass
class Outcome:
    results: dict[str, object]
    units: dict[str, str] = field(default_factory=dict)
    series: dict[str, Any] = field(default_factory=dict)
    """Time series and samples for plots (arrays), and the objects figures draw (scenes, sweeps)."""
    variables: dict[str, object] = field(default_factory=dict)
