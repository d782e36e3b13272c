# ament_pep257 (pydocstyle, convention pep257) over this package, as ruff.toml checks it.
# Missing docstrings (D1xx) and two-line summaries (D205) are allowed, as in ruff.toml.
# pydocstyle's D400 reads only the first line of such a summary, its D401 flags "The ...",
# its D402 takes any "name (" for the signature: ruff checks those (D400) or the house
# style allows them (D401). D403: a summary may start with an identifier (`phi`, `rclpy`).
from pathlib import Path

import pytest
from ament_pep257.main import main

PACKAGE = Path(__file__).resolve().parents[1]
IGNORE = "D100,D101,D102,D103,D104,D105,D106,D107,D205,D400,D401,D402,D403"


@pytest.mark.pep257
def test_pep257():
    assert main(argv=["--convention", "pep257", "--add-ignore", IGNORE, "--", str(PACKAGE)]) == 0
