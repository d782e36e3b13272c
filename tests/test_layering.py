"""The packages' layers hold (docs/architecture.md): a package imports only those below it.

seat_common <- seat_analysis <- seat_sim <- seat_optimizer <- seat_bringup. Every import
statement counts, at module level or inside a function; the source is parsed, not imported.
"""

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

SRC = Path(__file__).resolve().parents[1] / "ros_ws" / "src"
LAYERS = ("seat_common", "seat_analysis", "seat_sim", "seat_optimizer", "seat_bringup")


def imported_packages(path: Path) -> set[str]:
    """The top-level names of the absolute imports in one source file."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def upward_imports(pkg: str) -> list[str]:
    """'file: package' for every import of a seat_* package at or above pkg's layer."""
    allowed = set(LAYERS[: LAYERS.index(pkg) + 1])
    found = []
    for path in sorted((SRC / pkg).rglob("*.py")):
        for name in sorted(imported_packages(path)):
            if name.startswith("seat_") and name not in allowed:
                found.append(f"{path.relative_to(SRC)}: {name}")
    return found


def test_every_package_has_a_layer():
    packages = {p.name for p in SRC.iterdir() if (p / "package.xml").is_file()}
    assert packages == set(LAYERS)


@pytest.mark.parametrize("pkg", LAYERS)
def test_package_imports_only_lower_layers(pkg):
    assert upward_imports(pkg) == []


def test_the_check_sees_function_level_imports(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from seat_sim import model\n    import seat_bringup.demo\n")
    assert imported_packages(probe) == {"seat_sim", "seat_bringup"}
