"""package.xml lists what each package imports (rosdep keys), so `rosdep install` on a ROS 2
install brings every module the code needs; torch and pymoo (no usable rosdep key) are
documented in docs/ros_install.md instead.
"""

import ast
import functools
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws/src"
PACKAGES = ("seat_common", "seat_sim", "seat_analysis", "seat_optimizer", "seat_bringup")
# import name -> rosdep key (ROS packages are their own key)
ROSDEP = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "ruamel": "python3-ruamel.yaml",
    "matplotlib": "python3-matplotlib",
    "numba": "python3-numba",
    "zstandard": "python3-zstandard",
    "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip",
}
ROS = {
    "rclpy",
    "rcl_interfaces",
    "builtin_interfaces",
    "sensor_msgs",
    "geometry_msgs",
    "std_msgs",
    "std_srvs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "ament_index_python",
    "launch",
    "launch_ros",
}
DOCUMENTED = {
    "torch",
    "pymoo",
    "distributed",
    "pyarrow",
    "isal",
}  # pip: docs/ros_install.md


@functools.cache  # parsed once for all the tests of this module
def imports(pkg: str) -> frozenset[str]:
    """Top-level modules imported by a package's modules and launch files (not stdlib)."""
    files = [*(SRC / pkg / pkg).rglob("*.py"), *(SRC / pkg).glob("launch/*.py")]
    found = set()
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return frozenset(m for m in found if m not in sys.stdlib_module_names and m != pkg)


def dependencies(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    tags = ("depend", "exec_depend", "build_export_depend")
    return {e.text.strip() for t in tags for e in root.iter(t) if e.text}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_covers_every_import(pkg):
    deps = dependencies(pkg)
    missing = []
    for module in sorted(imports(pkg)):
        if module in DOCUMENTED:
            continue
        key = module if module in ROS or module in PACKAGES else ROSDEP.get(module)
        assert key is not None, f"{pkg} imports {module}: add its rosdep key to ROSDEP"
        if key not in deps:
            missing.append(key)
    assert not missing, f"{pkg}/package.xml lacks {', '.join(missing)}"


def test_modules_without_a_rosdep_key_are_documented_for_ros_users():
    used = set().union(*(imports(p) for p in PACKAGES)) & DOCUMENTED
    assert used == DOCUMENTED  # (drop a name here when the code stops using it)
    doc = (REPO / "docs/ros_install.md").read_text()
    for module in DOCUMENTED:
        pin = re.search(rf"^{module}==(\S+)$", (REPO / "requirements.txt").read_text(), re.M)
        assert pin and f"{module}=={pin.group(1)}" in doc, f"docs/ros_install.md: {module}"
    for needle in ("--system-site-packages", "PEP 668", "setuptools", "rosdep install"):
        assert needle in doc, needle
    assert "docs/ros_install.md" in (REPO / "README.md").read_text()
