"""Test-suite set-up: DDS isolation for every ROS test in this run, and the test tiers.

Each pytest run picks its own ROS_DOMAIN_ID (from the process id) and keeps discovery on
localhost, so parallel runs and other ROS graphs on the machine never see each other.
Set before any rclpy import. Tiers: see pytest.ini.
"""

import os
import sys
from pathlib import Path

import pytest


def _domain_id() -> str:
    """1..100: from SEATVIB_TEST_DOMAIN_ID or this run's id, plus the xdist worker's index
    (`make test` runs two workers: each its own DDS domain).
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")  # gw0, gw1, ... (unset: no xdist)
    index = int(worker[2:]) if worker.startswith("gw") and worker[2:].isdigit() else 0
    run = os.environ.get("PYTEST_XDIST_TESTRUNUID")  # shared by the workers of one run
    base = int(os.environ.get("SEATVIB_TEST_DOMAIN_ID", "0")) - 1
    if base < 0:
        base = int(run[:8], 16) if run else os.getpid()
    return str(1 + (base + index) % 100)


os.environ["ROS_DOMAIN_ID"] = _domain_id()
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
VENV_BIN = REPO / ".venv" / "bin"
if str(VENV_BIN) not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = str(VENV_BIN) + os.pathsep + os.environ.get("PATH", "")
sys.path.insert(0, str(REPO / "tests"))

TIERS = ("unit", "ros", "slow")
# modules that run `colcon build` of ros_ws/src: one xdist worker runs them one after another
COLCON_GROUP = ("test_workspace", "test_ros_install")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Exactly one tier per test: the closest tier marker (a test's own over its module's).
    A test without one fails the collection. The tier is then made the test's only tier
    marker, so `-m unit` selects by tier (before pytest's own -m deselection).
    """
    tiers, bad = {}, []
    for item in items:
        levels = [
            [m.name for m in node.own_markers if m.name in TIERS]
            for node in reversed(item.listchain())
        ]
        closest = next((names for names in levels if names), [])
        if len(closest) != 1:
            bad.append(f"{item.nodeid} ({'/'.join(closest) or 'no tier'})")
        else:
            tiers[item] = closest[0]
    if bad:
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        raise pytest.UsageError(
            f"every test needs exactly one tier marker of {', '.join(TIERS)} (pytestmark in "
            f"its module, or on the test): {'; '.join(bad[:5])}{more}"
        )
    for item, tier in tiers.items():
        for node in item.listchain()[:-1]:
            node.own_markers[:] = [m for m in node.own_markers if m.name not in TIERS]
        if not any(m.name == tier for m in item.own_markers):
            item.add_marker(tier)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        _schedule_for_xdist(items, tiers)


def _schedule_for_xdist(items, tiers) -> None:
    """Under `pytest -n N --dist loadgroup`: a module is one work unit (its module fixtures
    are made once; the colcon modules share one), and the modules with the slowest tier go
    first, so the long ones do not end the run on one worker while the other idles.
    """
    rank = {"slow": 0, "ros": 1, "unit": 2}
    module_rank: dict[str, int] = {}
    for item in items:
        name = item.module.__name__ if item.module else item.nodeid
        group = "colcon" if name in COLCON_GROUP else name
        if not any(m.name == "xdist_group" for m in item.iter_markers()):
            item.add_marker(pytest.mark.xdist_group(group))
        module_rank[group] = min(module_rank.get(group, 2), rank[tiers[item]])
    order = {id(item): n for n, item in enumerate(items)}

    def key(item):
        marks = [m for m in item.iter_markers() if m.name == "xdist_group"]
        group = marks[0].args[0] if marks and marks[0].args else item.nodeid
        return (module_rank.get(group, 2), order[id(item)])

    items.sort(key=key)
