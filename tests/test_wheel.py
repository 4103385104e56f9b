"""A wheel built from the checkout, installed into a fresh venv outside it, runs bundled problems.

The fresh venv gets the project's dependencies from the test venv's site-packages through a .pth
line (no download), and the wheel itself with ``--no-deps``; the test checks that ``toolkit`` is
imported from the wheel, not from the checkout (whose editable finder comes after it).
"""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent


def run(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600, **kwargs)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """bin/ of a fresh venv with the wheel installed."""
    folder = tmp_path_factory.mktemp("wheel")
    built = run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", folder / "dist", ROOT)
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = (folder / "dist").glob("toolkit-*.whl")
    env_dir = folder / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    site = run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    deps = sysconfig.get_paths()["purelib"]  # processed as a site dir: the dependencies' own .pth files work
    (Path(site) / "deps-from-test-venv.pth").write_text(f"import site; site.addsitedir({deps!r})\n")
    done = run(python, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", wheel)
    assert done.returncode == 0, done.stderr[-3000:]
    return env_dir / "bin"


def test_the_wheel_has_the_robots_and_problems(installed, tmp_path):
    where = run(installed / "python", "-c", "import toolkit; print(toolkit.__file__)", cwd=tmp_path)
    assert where.returncode == 0 and str(ROOT) not in where.stdout, where.stdout + where.stderr
    names = run(installed / "python", "-c", "import toolkit; print(toolkit.bundled_robots())", cwd=tmp_path)
    assert "phantom" in names.stdout and "omni" in names.stdout, names.stderr


def test_toolkit_runs_a_bundled_problem_by_name(installed, tmp_path):
    result = run(installed / "toolkit", "run", "phantom_4_statics", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "PASSED (2/2 checks)" in result.stdout and result.stdout.endswith("1 passed, 0 failed\n")
    listing = run(installed / "toolkit", "problems", cwd=tmp_path)
    assert listing.returncode == 0 and "phantom_4_statics" in listing.stdout
    version = run(installed / "toolkit", "--version", cwd=tmp_path)
    assert version.returncode == 0 and version.stdout.strip().startswith("toolkit 0.")
    bad = run(installed / "toolkit", "run", "phantom_4_statix", cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.startswith("toolkit: error: phantom_4_statix: ")
