"""The ROS 2 workspace: valid ament_python packages that colcon lists and builds."""

import configparser
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws/src"
PACKAGES = ("seat_common", "seat_sim", "seat_analysis", "seat_optimizer", "seat_bringup")
INTERFACE_EXECUTABLES = {
    "seat_common": set(),
    "seat_sim": {"simulator", "simulate", "calibrate"},
    "seat_analysis": {"analyzer", "analyze_bag", "analyze_fleet"},
    "seat_optimizer": {"optimizer", "optimize"},
    "seat_bringup": {"record_bag", "play_bag", "bag_info", "demo", "bringup"},
}


def entry_points(pkg: str) -> dict[str, str]:
    cfg = configparser.ConfigParser()
    cfg.read(SRC / pkg / "setup.cfg")
    items = cfg.get("options.entry_points", "console_scripts", fallback="").split("\n")
    return dict(item.replace(" ", "").split("=", 1) for item in items if item.strip())


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_is_format3_ament_python(pkg):
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == pkg
    email = root.find("maintainer").get("email")
    assert re.fullmatch(r"[^@\s]+@[^@\s]+\.[a-z]{2,}", email)
    assert root.find("export").findtext("build_type") == "ament_python"
    assert (SRC / pkg / "resource" / pkg).is_file()
    cfg = (SRC / pkg / "setup.cfg").read_text()
    assert f"script_dir=$base/lib/{pkg}" in cfg and f"install_scripts=$base/lib/{pkg}" in cfg


@pytest.mark.parametrize("pkg", PACKAGES)
def test_entry_points_are_interface_names_and_importable(pkg):
    for name, target in entry_points(pkg).items():
        assert name in INTERFACE_EXECUTABLES[pkg], f"{name} is not an INTERFACES.md executable"
        module, func = target.split(":")
        mod = __import__(module, fromlist=[func])
        assert callable(getattr(mod, func))
        assert shutil.which(name), f"{name} is not installed on PATH (.venv/bin)"


@pytest.fixture(scope="module")
def colcon_dirs(tmp_path_factory):
    if shutil.which("colcon") is None:
        pytest.fail("colcon is not installed (tools/bootstrap.sh installs it)")
    return tmp_path_factory.mktemp("colcon")


@pytest.mark.ros
def test_colcon_lists_every_package_as_ament_python(colcon_dirs):
    out = subprocess.run(
        ["colcon", "--log-base", str(colcon_dirs / "log"), "list", "--base-paths", str(SRC)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    listed = dict(re.findall(r"^(\S+)\s+\S+\s+\((\S+)\)$", out, re.M))
    assert listed == dict.fromkeys(PACKAGES, "ros.ament_python")


@pytest.mark.slow
def test_colcon_build_installs_packages_and_executables(colcon_dirs):
    install = colcon_dirs / "install"
    subprocess.run(
        [
            "colcon",
            "--log-base",
            str(colcon_dirs / "log"),
            "build",
            "--base-paths",
            str(SRC),
            "--build-base",
            str(colcon_dirs / "build"),
            "--install-base",
            str(install),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    for pkg in PACKAGES:
        share = install / pkg / "share"
        assert (share / "ament_index/resource_index/packages" / pkg).is_file()
        assert (share / pkg / "package.xml").is_file()
        for name in entry_points(pkg):
            assert (install / pkg / "lib" / pkg / name).is_file(), f"{pkg}/{name} not installed"
    for pkg in PACKAGES:  # every file of config/ and launch/ is installed
        for folder in ("config", "launch"):
            for path in (SRC / pkg / folder).glob("*"):
                assert (install / pkg / "share" / pkg / folder / path.name).is_file(), path
    for pkg in PACKAGES:  # every settings file (package data) beside its module
        (site,) = (install / pkg / "lib").glob("python3.*/site-packages")
        for path in (SRC / pkg / pkg).rglob("*.yaml"):
            assert (site / path.relative_to(SRC / pkg)).is_file(), path
