"""Every benchmark in one run (the ratios only mean something within one run).

Run: ``make bench`` (installs the bench extras: pin-pink, ikpy, roboticstoolbox-python), or
``.venv/bin/python benchmarks/run_all.py [N_TARGETS]``. Writes benchmarks/results/latest.json.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bench_diffik  # noqa: E402
import bench_forces  # noqa: E402
import bench_ik  # noqa: E402


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    results = {"machine": platform.platform(), "python": platform.python_version()}
    results.update(bench_diffik.main())
    print()
    results.update(bench_ik.main(n))
    print()
    results.update(bench_forces.main())
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "latest.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {out / 'latest.json'}")


if __name__ == "__main__":
    main()
