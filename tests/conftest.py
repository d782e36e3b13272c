"""Test-suite set-up: DDS isolation for every ROS test in this run, and the test tiers.

Each pytest run picks its own ROS_DOMAIN_ID (from the process id) and keeps discovery on
localhost, so parallel runs and other ROS graphs on the machine never see each other.
Set before any rclpy import. Tiers: see pytest.ini.
"""

import os
import sys
from pathlib import Path

import pytest

os.environ["ROS_DOMAIN_ID"] = os.environ.get("SEATVIB_TEST_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
VENV_BIN = REPO / ".venv" / "bin"
if str(VENV_BIN) not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = str(VENV_BIN) + os.pathsep + os.environ.get("PATH", "")
sys.path.insert(0, str(REPO / "tests"))

TIERS = ("unit", "ros", "slow")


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
