"""A name -> class registry, the extension point of problems and surrogates (as pymoo's
operators or rosbags' storage plugins): a new one is a class in its own module that calls
`register`.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """Classes by their ``name`` attribute, in registration order."""

    def __init__(self, what: str) -> None:
        self.what = what
        self._classes: dict[str, type[T]] = {}
        self.version = 0  # bumped at every change (the settings table rebuilds on it)

    def register(self, cls: type[T]) -> type[T]:
        """Add `cls` under ``cls.name`` (a class decorator); a second class under a taken
        name is refused.
        """
        name = getattr(cls, "name", None)
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"a {self.what} needs a `name` that is an identifier, got {name!r}")
        known = self._classes.get(name)
        if known is not None and known is not cls:
            raise ValueError(f"{self.what} {name!r} is already registered ({known.__qualname__})")
        self._classes[name] = cls
        self.version += 1
        return cls

    def unregister(self, name: str) -> None:
        if self._classes.pop(name, None) is not None:
            self.version += 1

    def __getitem__(self, name: str) -> type[T]:
        try:
            return self._classes[name]
        except KeyError:
            raise ValueError(
                f"unknown {self.what} {name!r} (known: {', '.join(self._classes)})"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._classes

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._classes))

    def names(self) -> tuple[str, ...]:
        return tuple(self._classes)

    def classes(self) -> tuple[type[T], ...]:
        return tuple(self._classes.values())


def import_submodules(package_name: str, package_path) -> None:
    """Import every module of a package (each registers what it defines)."""
    for info in pkgutil.iter_modules(package_path):
        if not info.name.startswith("_"):
            importlib.import_module(f"{package_name}.{info.name}")
