"""The toolkit command line: run problem files, view scenes, check and analyse robots.

Bundled problems are named without their folder (``toolkit run phantom_4_statics``;
``toolkit problems`` lists them), so a wheel install runs them too.

Exit codes: 0 everything ran and every check held; 1 a check failed; 2 a user mistake (bad
file, unknown robot or key, bad vector), reported on stderr in one line
``toolkit: error: FILE: FIELD: what is wrong``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from .errors import HapticFault, ToolkitError
from .progress import Progress

MAX_CHECK_SAMPLES = 100_000
"""Most configurations ``toolkit check`` compares (about 20 s; ``consistency.MAX_SAMPLES``)."""
MAX_SEED = 2**63 - 1
"""Largest ``--seed`` (numpy's generators take seeds 0..2**63-1 here)."""
PROBLEM_HELP = "a problem file, a directory of them, or a bundled problem's name (toolkit problems)"
ROBOT_HELP = "bundled robot name (see toolkit.bundled_robots()), or a robot .yaml or .urdf file"
TOOL_HELP = "for a URDF: the link that ends the chain (default: its only leaf link)"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # argparse's own mistakes: exit 2, one line
        self.exit(2, f"toolkit: error: {message}\n")


def _loads_back(text: str, file: str) -> None:
    """Refuse to write a URDF that our reader or Pinocchio's would not load back."""
    import pinocchio as pin

    from .urdf import read_urdf

    read_urdf(text, file, "tool")
    try:
        pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise ToolkitError(
            f"the exported URDF does not load back in Pinocchio ({exc}): not written", file=file
        ) from None


def _cmd_export_urdf(args: argparse.Namespace) -> int:
    from .robot import load_robot

    robot = load_robot(args.robot, tool=args.tool)
    text = robot.to_urdf()
    _loads_back(text, args.output)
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

    if not 1 <= args.samples <= MAX_CHECK_SAMPLES:
        raise ToolkitError(
            f"must be between 1 and {MAX_CHECK_SAMPLES:,}, got {args.samples}", field="--samples"
        )
    if not 0 <= args.seed <= MAX_SEED:
        raise ToolkitError(f"must be between 0 and {MAX_SEED:,}, got {args.seed}", field="--seed")
    report = check_consistency(load_robot(args.robot, tool=args.tool), samples=args.samples, seed=args.seed)
    print(report)
    return 0 if report.ok else 1


def _cmd_singularities(args: argparse.Namespace) -> int:
    from .robot import load_robot
    from .singular_sets import singular_set
    from .singularity import singularity
    from .validation import as_positive, as_vector

    robot = load_robot(args.robot, tool=args.tool)
    q = None if args.at is None else as_vector(args.at, robot.dof, "--at")
    tol = as_positive(args.tol, "--tol")
    print(singular_set(robot, budget=as_positive(args.budget, "--budget"), task=args.task))
    if q is not None:
        print(singularity(robot, q, tol=tol, task=args.task))
    return 0


class _Progress:
    """A one-line progress bar on stderr when it is a terminal; silent when piped."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.label, self.done = total, label, 0
        self.enabled = sys.stderr.isatty()

    def _draw(self, fraction: float, name: str) -> None:
        width = 30
        filled = int(width * min(max(fraction, 0.0), 1.0))
        bar = "#" * filled + "." * (width - filled)
        sys.stderr.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {name[:40]:<40}")
        sys.stderr.flush()

    def partial(self, name: str) -> Progress | None:
        """A callback for the item now running, ``(done, total)`` of its own work, or None when
        piped."""
        if not self.enabled:
            return None
        return lambda done, total: self._draw((self.done + done / max(total, 1)) / self.total, name)

    def step(self, name: str) -> None:
        self.done += 1
        if self.enabled:
            self._draw(self.done / self.total, name)

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + " " * 100 + "\r")
            sys.stderr.flush()


def _cmd_run(args: argparse.Namespace) -> int:
    import json

    from .problem import JSON_VERSION, load_problem, problem_files, run_problem

    problems = [load_problem(f) for f in problem_files(args.path)]  # every file valid before any runs
    progress = _Progress(len(problems), "running")
    results = []
    for problem in problems:
        result = run_problem(problem, progress=progress.partial(Path(problem.file).name))
        results.append(result)
        progress.step(Path(problem.file).name)
        if not args.quiet:
            if progress.enabled:
                progress.close()
            print(result, flush=True)
    progress.close()
    passed = sum(r.passed for r in results)
    print(f"{passed} passed, {len(results) - passed} failed")
    if args.json:
        payload = {
            "version": JSON_VERSION,
            "problems": [r.to_json() for r in results],
            "summary": {"passed": passed, "failed": len(results) - passed},
        }
        try:
            Path(args.json).write_text(json.dumps(payload, indent=2, ensure_ascii=False))
        except OSError as exc:
            raise ToolkitError(f"cannot write: {exc.strerror}", file=args.json) from None
    return 0 if passed == len(results) else 1


def _view_scene(args: argparse.Namespace):
    """The scene ``toolkit view`` shows: a problem's result, or a robot at ``--q``."""
    import numpy as np

    from .bundled import bundled_problems, bundled_robots
    from .problem import is_problem_file, load_problem, resolve_problem, run_problem
    from .robot import load_robot
    from .suggest import did_you_mean
    from .validation import as_vector
    from .viz.problem_scenes import problem_scene
    from .viz.robot_drawing import robot_scene

    target = args.target
    path = resolve_problem(target)
    if path is None and not Path(target).suffix and target not in bundled_robots():
        hint = did_you_mean(target, bundled_problems() + bundled_robots())
        raise ToolkitError(
            f"unknown problem or robot {target!r} ({hint + ' ' if hint else ''}toolkit problems lists the "
            f"problems; robots: {', '.join(bundled_robots())}; or give a file)"
        )
    if path is not None and is_problem_file(path):
        if args.q is not None:
            raise ToolkitError("a problem file sets its own configuration", field="--q")
        result = run_problem(load_problem(path))
        return result.problem.file, problem_scene(result)
    robot = load_robot(target, tool=args.tool)
    q = (robot.lower + robot.upper) / 2 if args.q is None else as_vector(args.q, robot.dof, "--q")
    return f"{robot.name} at q = {np.array2string(q, precision=4)}", robot_scene(robot, q)


def _cmd_view(args: argparse.Namespace) -> int:
    what, scene = _view_scene(args)
    with scene:
        if args.html is not None:
            try:
                Path(args.html).write_text(scene.page())
            except OSError as exc:
                raise ToolkitError(f"cannot write: {exc.strerror}", file=args.html) from None
            print(
                f"wrote {args.html} (self-contained meshcat page; its replay button plays the motion again)"
            )
            return 0
        print(f"meshcat scene of {what} at {scene.url()}  (Ctrl-C to stop)", flush=True)
        print(f"legend: {scene.legend_text()}", flush=True)
        import time

        _interrupt_on_sigterm()
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            return 0


def _cmd_problems(args: argparse.Namespace) -> int:
    from .bundled import problems_dir
    from .problem import problem_files
    from .problem.order import sheet_key
    from .yamlio import load_yaml

    raw: dict[Path, Any] = {f: load_yaml(f, ToolkitError) for f in problem_files(problems_dir())}
    files = sorted(raw, key=lambda f: sheet_key(f, *(raw[f].get(k, "") for k in ("source", "kind", "robot"))))
    width = max(len(f.stem) for f in files)
    for f in files:
        print(f"{f.stem:<{width}}  {raw[f].get('title', '')}")
    print(f"{len(files)} bundled problems, in the sheet's order; to run them:")
    for command, what in (
        (f"toolkit run {files[0].stem}", "one, by its name"),
        (f"toolkit run {shlex.quote(str(problems_dir()))} -q", "all of them (the summary line only)"),
        ("toolkit report -o report", "all of them, into report/index.html with figures and scenes"),
    ):
        print(f"  {command:<{width + 12}}  # {what}")
    return 0


def _cmd_new_robot(args: argparse.Namespace) -> int:
    from .templates import write_robot_template

    path = write_robot_template(args.name, args.dh, args.output)
    kind = {"standard": "standard-DH", "modified": "modified-DH", "urdf": "URDF"}[args.dh]
    check = f"toolkit check {shlex.quote(str(path))}"
    print(f"wrote {path}: a commented {kind} robot file; edit it, then: {check}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from .bundled import problems_dir
    from .viz.report import write_report

    path = problems_dir() if args.path is None else args.path
    index, passed, total = write_report(path, args.output, progress=_Progress)
    print(f"wrote {index}: {passed} of {total} problems passed")
    return 0 if passed == total else 1


def _cmd_haptics(args: argparse.Namespace) -> int:
    from .haptics.loop import MAX_RATE, MAX_SECONDS
    from .problem import load_problem, resolve_problem
    from .problem.runners import Context, build_haptic_loop

    problem = load_problem(resolve_problem(args.file) or args.file)  # a bundled name, as run takes
    if problem.kind != "haptic_rendering":
        raise ToolkitError(
            f"toolkit haptics runs a haptic_rendering problem, not {problem.kind!r}",
            file=args.file,
            field="kind",
        )
    options: Any = problem.options  # a haptic_rendering problem's options
    seconds = options.seconds if args.seconds is None else args.seconds
    if not 0 < seconds <= MAX_SECONDS:
        raise ToolkitError(f"must be in (0, {MAX_SECONDS:g}] s, got {seconds:g}", field="--seconds")
    if args.rate is not None and not 1 <= args.rate <= MAX_RATE:
        raise ToolkitError(f"must be between 1 and {MAX_RATE:g} Hz, got {args.rate:g}", field="--rate")
    if not 1 <= args.watchdog <= 10_000:
        raise ToolkitError(f"must be between 1 and 10,000 periods, got {args.watchdog:g}", field="--watchdog")
    loop, _ = build_haptic_loop(
        Context(problem.robot, problem.inputs, problem.options, problem.file), args.rate, args.watchdog
    )
    realtime = not args.simulated_time
    mode = "realtime" if realtime else "as fast as it goes (not realtime)"
    print(
        f"{args.file}: {problem.spec.title}\nrunning {seconds:g} s at {loop.rate:g} Hz, {mode}...", flush=True
    )
    _interrupt_on_sigterm()
    try:
        result = loop.run(seconds, realtime=realtime)
    except HapticFault as fault:  # the device is already at zero torque
        if fault.run is not None:
            print(f"before the fault: {fault.run}")
        raise
    except KeyboardInterrupt:
        print(f"interrupted; zero torque sent. {loop.last_run}", flush=True)
        return 130
    print(result)
    return 0


def _interrupt_on_sigterm() -> None:
    """SIGTERM leaves through the same path as Ctrl-C (the CLI owns this process; the library
    never installs handlers)."""
    import signal

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)


def _cmd_cache(args: argparse.Namespace) -> int:
    from . import cache

    if args.action == "clear":
        removed = cache.clear_disk()
        print(f"removed {removed} libraries from {cache.cache_dir()}")
        return 0
    print(cache.cache_info())
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .batch.sweep import load_sweep, plot_sweep, run_sweep, write_table
    from .validation import as_count

    sweep = load_sweep(args.file)  # the whole file valid before any work
    workers = None if args.workers is None else as_count(args.workers, "--workers", minimum=1, maximum=256)
    progress = _Progress(len(sweep.designs), "sweep")
    try:
        result = run_sweep(
            sweep,
            client=args.scheduler,
            workers=workers,
            progress=lambda done, total: progress.step(f"design {done}/{total}"),
        )
    except ToolkitError as exc:
        if exc.field != "client" or exc.file is not None:
            raise
        raise ToolkitError(exc.message, field="--scheduler", value=args.scheduler) from None
    finally:
        progress.close()
    out = Path(args.output)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ToolkitError(f"cannot create: {exc.strerror}", file=str(out)) from None
    stem = Path(args.file).stem
    table = write_table(result, out / f"{stem}.{args.format}")
    figure = plot_sweep(result, out / f"{stem}.png")
    print(result)
    print(f"wrote {table} and {figure}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="toolkit", description=__doc__.split("\n\n")[0].replace("\n", " "))
    parser.add_argument("--version", action="version", version=f"toolkit {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_problem_commands(sub)
    _add_authoring_commands(sub)
    _add_robot_commands(sub)
    _add_tool_commands(sub)
    return parser


def _add_problem_commands(sub) -> None:
    """The commands on problem files: run, view, problems, report."""
    p = sub.add_parser("run", help="run problem files, print results, check expectations")
    p.add_argument("path", metavar="FILE|DIR|NAME", help=PROBLEM_HELP)
    p.add_argument("--json", metavar="OUT", help="also write every result as JSON to OUT")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the summary line")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser(
        "view", help="meshcat scene of a problem or of a robot at --q: live, or a static page with --html"
    )
    p.add_argument(
        "target",
        metavar="ROBOT|FILE",
        help="a problem file or bundled problem name, or a robot (" + ROBOT_HELP + ")",
    )
    p.add_argument(
        "--q", type=float, nargs="+", metavar="Q", help="joint values of a robot (default: mid-range)"
    )
    p.add_argument("--tool", help=TOOL_HELP)
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained static page instead")
    p.set_defaults(func=_cmd_view)
    p = sub.add_parser("problems", help="list the bundled problems (toolkit run NAME runs one)")
    p.set_defaults(func=_cmd_problems)
    p = sub.add_parser("report", help="run every problem and write a report with plots")
    p.add_argument(
        "path",
        metavar="DIR",
        nargs="?",
        default=None,
        help="problems directory (default: the bundled problems)",
    )
    p.add_argument("-o", "--output", default="report", help="report folder (default: report)")
    p.set_defaults(func=_cmd_report)


def _add_authoring_commands(sub) -> None:
    """The commands that write templates and run haptic loops: new, haptics."""
    p = sub.add_parser("new", help="write a commented template: toolkit new robot NAME")
    kinds = p.add_subparsers(dest="what", required=True, parser_class=_Parser)
    q = kinds.add_parser("robot", help="a robot file that toolkit check passes, to edit")
    q.add_argument("name", metavar="NAME", help="the robot's name (also the file's, NAME.yaml or NAME.urdf)")
    q.add_argument(
        "--dh",
        choices=("standard", "modified", "urdf"),
        default="standard",
        help="standard DH (default), modified DH (Craig), or a URDF",
    )
    q.add_argument("-o", "--output", metavar="FILE", help="file to write (default NAME.yaml, NAME.urdf)")
    q.set_defaults(func=_cmd_new_robot)
    p = sub.add_parser("haptics", help="run a haptic_rendering problem's loop in real time, print its timing")
    p.add_argument("file", metavar="FILE", help="a problem file of kind haptic_rendering")
    p.add_argument("--seconds", type=float, help="how long to run (default: the file's options.seconds, 10)")
    p.add_argument("--rate", type=float, help="loop rate [Hz] (default: the file's options.rate)")
    p.add_argument(
        "--simulated-time", action="store_true", help="run the ticks as fast as they go (no timing table)"
    )
    p.add_argument(
        "--watchdog",
        type=float,
        default=3.0,
        help="realtime deadline of a tick, in periods: later, zero torque and a fault (default: 3)",
    )
    p.set_defaults(func=_cmd_haptics)


def _add_robot_commands(sub) -> None:
    """The commands on robot files: export-urdf, check, singularities."""
    p = sub.add_parser("export-urdf", help="write the URDF of a robot file (end frame 'tool')")
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--tool", help=TOOL_HELP)
    p.add_argument("-o", "--output", required=True, help="URDF file to write, or - for stdout")
    p.set_defaults(func=_cmd_export_urdf)
    p = sub.add_parser("check", help="CasADi vs Pinocchio vs URDF vs closed forms, worst gaps")
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--tool", help=TOOL_HELP)
    p.add_argument("--samples", type=int, default=300, help="random configurations (default 300)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.set_defaults(func=_cmd_check)
    p = sub.add_parser(
        "singularities", help="the symbolic singular set (det J factored), each factor explained"
    )
    p.add_argument("robot", help=ROBOT_HELP)
    p.add_argument("--tool", help=TOOL_HELP)
    p.add_argument(
        "--at", type=float, nargs="+", metavar="Q", help="also report the Jacobian at these joint values"
    )
    p.add_argument("--tol", type=float, default=1e-6, help="relative σ_min/σ_max below which q is singular")
    p.add_argument(
        "--task",
        choices=("position", "pose"),
        default="position",
        help="the Jacobian: of the tool point or of the tool pose (the set, and at --at)",
    )
    p.add_argument(
        "--budget", type=float, default=10.0, help="seconds the symbolic work may take (default 10)"
    )
    p.set_defaults(func=_cmd_singularities)


def _add_tool_commands(sub) -> None:
    """The commands of the tools around: sweep, cache."""
    p = sub.add_parser("sweep", help="a design sweep (parameters, criterion, samples) from a YAML file")
    p.add_argument("file", metavar="FILE", help="a sweep file (see toolkit.batch.sweep)")
    p.add_argument(
        "-o", "--output", default="sweep", help="folder for the table and the plot (default: sweep)"
    )
    p.add_argument(
        "--format", choices=("csv", "parquet"), default="csv", help="table format (parquet: pyarrow)"
    )
    p.add_argument("--workers", type=int, help="threads in this process (default: one per core)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster: tcp://host:8786, or 'local' for a LocalCluster",
    )
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("cache", help="the compile cache: what it holds, or empty it")
    p.add_argument(
        "action", choices=("info", "clear"), help="info: sizes and counts; clear: remove every entry"
    )
    p.set_defaults(func=_cmd_cache)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("toolkit")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ToolkitError as exc:  # one line, whatever a message quotes
        print(f"toolkit: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
