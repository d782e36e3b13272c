"""Surrogates by name (the `surrogate` setting). A new surrogate is one module here (or
anywhere imported before the run) that defines a `Surrogate` subclass and decorates it with
`register_surrogate`; its settings join the optimizer's table.
"""

from __future__ import annotations

from ..registry import Registry, import_submodules
from .base import AssessPlan, Surrogate

SURROGATES: Registry[Surrogate] = Registry("surrogate")
register_surrogate = SURROGATES.register

__all__ = ["SURROGATES", "AssessPlan", "Surrogate", "register_surrogate"]

import_submodules(__name__, __path__)
