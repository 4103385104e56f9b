"""Every benchmark in one run (the ratios only mean something within one run).

Run: ``make bench`` (installs the bench extras: pin-pink, ikpy, roboticstoolbox-python), or
``.venv/bin/python benchmarks/run_all.py [N_TARGETS]``. Writes benchmarks/results/latest.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import json
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bench_arms  # noqa: E402
import bench_capability  # noqa: E402
import bench_diffik  # noqa: E402
import bench_forces  # noqa: E402
import bench_geometry  # noqa: E402
import bench_ik  # noqa: E402
import bench_open_core  # noqa: E402
import bench_startup  # noqa: E402


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    results = {"machine": platform.platform(), "python": platform.python_version()}
    results.update(bench_diffik.main())
    placo_python = Path(__file__).parent / ".venv-placo" / "bin" / "python"
    if placo_python.exists():  # PlaCo needs pin 3.8: its own venv (make bench-placo)
        import subprocess

        import toolkit

        urdf = Path(__file__).parent / "results" / "phantom.urdf"
        urdf.parent.mkdir(exist_ok=True)
        urdf.write_text(toolkit.load_robot("phantom").to_urdf())
        run = subprocess.run(
            [str(placo_python), str(Path(__file__).parent / "bench_placo.py"), str(urdf)],
            capture_output=True,
            text=True,
        )
        print(run.stdout.rstrip() or run.stderr.strip().splitlines()[-1])
    else:
        print("  (PlaCo: run 'make bench-placo' once to set up its venv)")
    print()
    results.update(bench_ik.main(n))
    print()
    results.update(bench_forces.main())
    print()
    results.update(bench_capability.main())
    print()
    results.update(bench_open_core.main())
    print()
    results.update(bench_startup.main())
    print()
    results.update(bench_arms.main())
    print()
    results.update(bench_geometry.main())
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "latest.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {out / 'latest.json'}")


if __name__ == "__main__":
    main()
