"""Optimization problems by name (the `problem` setting). A new problem is one module here
that defines a `Problem` subclass and decorates it with `register_problem`.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..registry import Registry, import_submodules
from .base import Constraint, Problem, Quantity

PROBLEMS: Registry[Problem] = Registry("problem")
register_problem = PROBLEMS.register


def build_problem(settings: Mapping) -> Problem:
    """The problem a complete, validated settings mapping names."""
    return PROBLEMS[settings["problem"]].from_settings(settings)


__all__ = ["PROBLEMS", "Constraint", "Problem", "Quantity", "build_problem", "register_problem"]

import_submodules(__name__, __path__)
