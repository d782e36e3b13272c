"""The functional core imports without rclpy (the brief: functional core, thin ROS shell).

The imports run in a fresh interpreter: in the test process the ROS tests load rclpy anyway.
Every module is core (must stay rclpy-free) unless it is listed in ROS_MODULES (the ROS shell),
so a new module is checked without being listed.
"""

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros  # fresh interpreters: ~7 s, too long for the unit tier

SRC = Path(__file__).resolve().parents[1] / "ros_ws" / "src"

ROS_MODULES = (  # nodes, their shared ROS helpers, the executables around them
    "seat_common.ros",
    "seat_common.ros.samples",
    "seat_sim.simulator_node",
    "seat_analysis.analyzer_node",
    "seat_optimizer.optimizer_node",
    "seat_optimizer.set_parameters",
    "seat_bringup.record_node",
    "seat_bringup.cli_record_bag",
    "seat_bringup.cli_play_bag",
    "seat_bringup.cli_bringup",
    "seat_bringup.demo",
    "seat_bringup.demo_nodes",
)


def _modules() -> set[str]:
    """Map ros_ws/src/PKG/PKG/a/b.py -> PKG.a.b, PKG/PKG/a/__init__.py -> PKG.a."""
    return {
        ".".join(p.relative_to(SRC).with_suffix("").parts[1:]).removesuffix(".__init__")
        for p in SRC.glob("seat_*/seat_*/**/*.py")
    }


CORE_MODULES = tuple(sorted(_modules() - set(ROS_MODULES)))

# Imports the modules in order; prints the first one after which rclpy is loaded.
_FIRST_TO_LOAD_RCLPY = """
import importlib, sys
for name in sys.argv[1:]:
    importlib.import_module(name)
    if "rclpy" in sys.modules:
        print(name)
        break
"""


def rclpy_importers(modules) -> list[str]:
    """The modules that load rclpy when imported (each found in a fresh interpreter)."""
    found, rest = [], list(modules)
    while rest:
        done = subprocess.run(
            [sys.executable, "-c", _FIRST_TO_LOAD_RCLPY, *rest],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 0, done.stderr
        name = done.stdout.strip()
        if not name:
            break
        found.append(name)
        rest = rest[rest.index(name) + 1 :]
    return found


def test_core_modules_import_without_rclpy():
    assert rclpy_importers(CORE_MODULES) == []


def test_the_check_sees_a_module_that_loads_rclpy():
    modules = (
        "seat_sim.params",
        "seat_common.ros",
        "seat_sim.model",
        "seat_sim.simulator_node",
    )
    assert rclpy_importers(modules) == ["seat_common.ros", "seat_sim.simulator_node"]


def test_every_listed_ros_module_exists():
    assert set(ROS_MODULES) <= _modules()
    assert len(CORE_MODULES) > 50  # the glob found the packages
