"""Data files of the suite's packages: a package's config/ in its source tree (editable
installs, this repo's .venv), else the installed share/<package>/config of an ament index.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path


def config_path(package: str, name: str) -> Path:
    """Path of `name` in `package`'s config/ folder; FileNotFoundError if neither has it."""
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        source = Path(spec.origin).resolve().parents[1] / "config" / name
        if source.exists():
            return source
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory(package)) / "config" / name
        if installed.exists():
            return installed
    except (ImportError, LookupError, ValueError, OSError):  # no ament index, no package
        pass
    raise FileNotFoundError(f"{package} config file '{name}' not found")
