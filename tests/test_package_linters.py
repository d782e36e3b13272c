"""Each package's test/ linters (ament_flake8, ament_pep257) pass, run as colcon test runs them.

pytest in the package's directory, on its test/ folder; a failure shows the linter's report.
"""

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

SRC = Path(__file__).resolve().parents[1] / "ros_ws" / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())


def test_every_package_has_the_linters():
    assert PACKAGES, SRC
    for pkg in PACKAGES:
        tests = {p.name for p in (SRC / pkg / "test").glob("test_*.py")}
        assert {"test_flake8.py", "test_pep257.py"} <= tests, pkg
        xml = (SRC / pkg / "package.xml").read_text()
        assert "<test_depend>ament_flake8</test_depend>" in xml, pkg
        assert "<test_depend>ament_pep257</test_depend>" in xml, pkg


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_linters_pass(pkg):
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test"],
        cwd=SRC / pkg,
        capture_output=True,
        text=True,
        timeout=280,
    )
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert "2 passed" in run.stdout, run.stdout[-2000:]
