"""Which bags a fleet run analyses, and which vehicle each belongs to (no rclpy)."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from seat_common.cli import CliError

BAG_SUFFIXES = (".mcap", ".db3")
VEHICLE_RULES = "tag[:KEY] (default tag:vehicle), parent, regex:PATTERN, none"


def _is_bag_dir(path: Path) -> bool:
    return (path / "metadata.yaml").is_file()


def _walk(folder: Path) -> list[Path]:
    """The bags in ``folder``: directories with a metadata.yaml (not descended into) and
    bare .mcap/.db3 files outside them, sorted.
    """
    found = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        here = Path(root)
        if _is_bag_dir(here):
            found.append(here)
            dirs[:] = []
            continue
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        found.extend(here / f for f in files if f.endswith(BAG_SUFFIXES))
    return sorted(found)


def find_bags(inputs: list[str]) -> list[Path]:
    """Every bag of the inputs (a bag directory, a .mcap/.db3 file, or a folder searched for
    bags), in input order, each once. CliError for an input that does not exist or a folder
    without bags: nothing would be analysed for it.
    """
    bags: list[Path] = []
    seen: set[Path] = set()
    for given in inputs:
        p = Path(given)
        if not p.exists():
            raise CliError(f"no such bag or folder: '{given}'")
        if p.is_file() and p.name == "metadata.yaml":
            p = p.parent
        if p.is_file() or _is_bag_dir(p):
            found = [p]
        else:
            found = _walk(p)
            if not found:
                raise CliError(f"no bags in '{given}' (no metadata.yaml, .mcap or .db3 below it)")
        for bag in found:
            key = bag.resolve()
            if key not in seen:
                seen.add(key)
                bags.append(bag)
    return bags


@dataclass(frozen=True)
class VehicleRule:
    """How a bag's vehicle is named: ``tag`` a key of the bag's metadata custom_data,
    ``parent`` the bag's parent folder, ``regex`` the first group (or the match) of a
    pattern searched in the bag's path, ``none``.
    """

    kind: str
    arg: str = ""

    @classmethod
    def parse(cls, text: str) -> VehicleRule:
        kind, _, arg = text.partition(":")
        if kind == "tag":
            return cls("tag", arg or "vehicle")
        if kind in ("parent", "none") and not arg:
            return cls(kind)
        if kind == "regex" and arg:
            try:
                re.compile(arg)
            except re.error as exc:
                raise CliError(f"--vehicle-from: bad regular expression {arg!r}: {exc}") from None
            return cls("regex", arg)
        raise CliError(f"--vehicle-from: unknown rule {text!r} (rules: {VEHICLE_RULES})")

    def vehicle(self, bag: Path, custom_data: dict | None) -> str | None:
        """The vehicle of ``bag`` (None if the rule finds none)."""
        if self.kind == "tag":
            value = (custom_data or {}).get(self.arg)
            return str(value) if value not in (None, "") else None
        if self.kind == "parent":
            parent = bag.resolve().parent.name
            return parent or None
        if self.kind == "regex":
            m = re.search(self.arg, bag.as_posix())
            if m is None:
                return None
            return (m.group(1) if m.re.groups else m.group(0)) or None
        return None

    def __str__(self) -> str:
        return f"{self.kind}:{self.arg}" if self.arg else self.kind
