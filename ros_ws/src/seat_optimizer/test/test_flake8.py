# ament_flake8 over this package, configured by the [flake8] section of its setup.cfg.
from pathlib import Path

import pytest
from ament_flake8.main import main_with_errors

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
def test_flake8():
    rc, errors = main_with_errors(argv=["--config", str(PACKAGE / "setup.cfg"), str(PACKAGE)])
    assert rc == 0, f"{len(errors)} code style errors:\n" + "\n".join(errors)
