"""Identification plugins: the entry point group ``seat_analysis.identifiers``. A package
that provides a seat model (seat_sim) registers an identifier there; seat_analysis never
imports it. docs/analysis.md, "Seat condition".
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Protocol

import numpy as np

GROUP = "seat_analysis.identifiers"


class Identifier(Protocol):
    """What an entry point of the group loads (a class or a factory without arguments)."""

    def identify(self, record, seat: dict, settings: dict) -> dict:
        """Fit the seat's K1 and C1 to a condition.Record, the other parameters of `seat`
        (a name -> value mapping, SI) fixed: {"estimate": {"K1", "C1"}, "seat": every
        parameter of the fitted seat, "fit": {...}}. ValueError with a reason.
        """

    def response(self, record, seat: dict) -> np.ndarray:
        """The seat acceleration the model of `seat` gives for the record's floor."""


def available() -> list[str]:
    """Names of the installed identifiers."""
    return sorted(ep.name for ep in entry_points(group=GROUP))


def load(name: str = "") -> tuple[Identifier | None, str]:
    """(an identifier, "") or (None, why not): `name`, or the first installed one."""
    found = {ep.name: ep for ep in entry_points(group=GROUP)}
    if not found:
        return None, (
            f"identification not available: no identifier is installed (entry point group {GROUP})"
        )
    if name and name not in found:
        return None, (
            f"identification not available: no identifier '{name}' "
            f"(installed: {', '.join(sorted(found))})"
        )
    ep = found[name or sorted(found)[0]]
    try:
        return ep.load()(), ""
    except Exception as exc:  # a broken plugin must not stop the analysis
        return None, f"identification not available: identifier '{ep.name}' fails to load ({exc})"
