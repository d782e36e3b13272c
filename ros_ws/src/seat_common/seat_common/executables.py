"""Where a package's executable is, the way `ros2 run` and launch_ros find it (no rclpy).

First `<prefix>/lib/<package>/<name>` of the package's ament index prefix (a `colcon build`
install space, or /opt/ros/<distro>), then the folder of this interpreter (a venv's bin/),
then PATH.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path


def ament_executable(package: str, name: str) -> Path | None:
    """`<prefix>/lib/<package>/<name>` when the ament index has `package` and it is
    executable there; None otherwise (no index, no such package or file).
    """
    try:
        from ament_index_python.packages import get_package_prefix

        prefix = get_package_prefix(package)
    except (ImportError, LookupError, ValueError, OSError):  # no index, or not in it
        return None
    path = Path(prefix) / "lib" / package / name
    return path if path.is_file() and os.access(path, os.X_OK) else None


def find_executable(package: str, name: str) -> str | None:
    """The path of `package`'s executable `name`, or None if it is nowhere."""
    found = ament_executable(package, name)
    if found is not None:
        return str(found)
    beside = shutil.which(name, path=str(Path(sys.executable).parent))
    return beside or shutil.which(name)
