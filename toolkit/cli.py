"""The ``toolkit`` command line.

Exit codes: 0 everything ran and every check held; 1 a check failed; 2 a user
mistake (bad file, unknown robot or key, bad vector), reported on stderr in one
line ``toolkit: error: FILE: FIELD: what is wrong``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import ToolkitError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own mistakes: exit 2, one line
        self.exit(2, f"toolkit: error: {message}\n")


def _cmd_export_urdf(args: argparse.Namespace) -> int:
    from .robot import load_robot

    robot = load_robot(args.robot)
    text = robot.to_urdf()
    if args.output == "-":
        sys.stdout.write(text)
    else:
        try:
            Path(args.output).write_text(text)
        except OSError as exc:
            raise ToolkitError(f"cannot write: {exc.strerror}", file=args.output) from None
        print(f"wrote {args.output} ({robot.dof} joints, end frame 'tool')")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from .consistency import check_consistency
    from .robot import load_robot

    report = check_consistency(load_robot(args.robot), samples=args.samples, seed=args.seed)
    print(report)
    return 0 if report.ok else 1


def _cmd_singularities(args: argparse.Namespace) -> int:
    from .robot import load_robot
    from .singularity import singular_set, singularity

    robot = load_robot(args.robot)
    print(singular_set(robot))
    if args.at is not None:
        from .validation import as_vector

        print(singularity(robot, as_vector(args.at, robot.dof, "--at"), tol=args.tol))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="toolkit", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("export-urdf", help="write the URDF of a robot file (end frame 'tool')")
    p.add_argument("robot", help="bundled robot name (phantom, rrpr) or path to a robot YAML file")
    p.add_argument("-o", "--output", required=True, help="URDF file to write, or - for stdout")
    p.set_defaults(func=_cmd_export_urdf)

    p = sub.add_parser("check", help="CasADi vs Pinocchio vs URDF vs closed forms, worst gaps")
    p.add_argument("robot", help="bundled robot name or path to a robot YAML file")
    p.add_argument("--samples", type=int, default=300, help="random configurations (default 300)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("singularities", help="the symbolic singular set (det J factored), each factor explained")
    p.add_argument("robot", help="bundled robot name or path to a robot YAML file")
    p.add_argument("--at", type=float, nargs="+", metavar="Q", help="also report the Jacobian at these joint values")
    p.add_argument("--tol", type=float, default=1e-6, help="relative σ_min/σ_max below which q is singular")
    p.set_defaults(func=_cmd_singularities)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ToolkitError as exc:
        print(f"toolkit: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
