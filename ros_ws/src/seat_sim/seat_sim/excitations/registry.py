"""The excitation kinds by name (like rosbags' storage plugins): a kind is an Excitation
subclass in its own module, decorated with :func:`register`. Its run settings, the
`excitation` choices, the simulator's parameters and the simulate flags come from here.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping

from seat_common.settings import SettingSpec

from .base import Excitation

_KINDS: dict[str, type[Excitation]] = {}
_version = 0


def register(cls: type[Excitation]) -> type[Excitation]:
    """Class decorator: add an excitation kind (its run settings are checked against those of
    the other kinds first: a shared name must agree in type, default, unit and range).
    """
    if not (isinstance(cls, type) and issubclass(cls, Excitation)):
        raise TypeError(f"{cls!r} is not an Excitation subclass")
    name = cls.name
    if not isinstance(name, str) or not name.isidentifier() or name == Excitation.name:
        raise ValueError(f"{cls.__name__}.name must be an identifier naming the kind")
    if name in _KINDS:
        raise ValueError(f"excitation '{name}' is registered already ({_KINDS[name].__name__})")
    if cls.arguments.__func__ is Excitation.arguments.__func__:
        raise ValueError(f"{cls.__name__} must define arguments(settings, fs)")
    _merge({**_KINDS, name: cls})
    _KINDS[name] = cls
    _bump()
    return cls


def unregister(name: str) -> None:
    """Remove a kind (a plugin replacing it, or a test cleaning up)."""
    del _KINDS[name]
    _bump()


def _bump() -> None:
    global _version
    _version += 1


def version() -> int:
    """Changes at every (un)registration: tables generated from the registry are stale."""
    return _version


def kinds() -> tuple[str, ...]:
    """The registered kinds by ``position``, then in registration order."""
    order = {name: i for i, name in enumerate(_KINDS)}
    return tuple(sorted(_KINDS, key=lambda name: (_KINDS[name].position, order[name])))


def kind_class(kind) -> type[Excitation]:
    """The class of a kind name (case and surrounding blanks ignored); ValueError if unknown."""
    key = kind.strip().lower() if isinstance(kind, str) else None
    if key not in _KINDS:
        raise ValueError(f"unknown excitation {kind!r}: choose one of {', '.join(kinds())}")
    return _KINDS[key]


def summaries() -> dict[str, str]:
    """kind -> its few-word summary."""
    return {name: _KINDS[name].summary for name in kinds()}


def _merge(classes: Mapping[str, type[Excitation]]) -> dict[str, SettingSpec]:
    users: dict[str, list[str]] = {}
    specs: dict[str, SettingSpec] = {}
    texts: dict[str, dict[str, list[str]]] = {}
    for kind, cls in sorted(classes.items(), key=lambda item: item[1].position):
        for spec in cls.run_settings:
            first = specs.setdefault(spec.name, spec)
            if _shape(first) != _shape(spec):
                raise ValueError(
                    f"excitation '{kind}' declares run setting '{spec.name}' unlike "
                    f"{', '.join(users[spec.name])}: type, default, unit and range must agree"
                )
            users.setdefault(spec.name, []).append(kind)
            texts.setdefault(spec.name, {}).setdefault(spec.description, []).append(kind)
    return {
        name: dataclasses.replace(
            spec,
            kinds=tuple(users[name]),
            description="; ".join(f"{d} ({', '.join(k)})" for d, k in texts[name].items()),
        )
        for name, spec in specs.items()
    }


def _shape(spec: SettingSpec) -> tuple:
    return (
        type(spec.default),
        spec.default,
        spec.unit,
        spec.minimum,
        spec.maximum,
        spec.choices,
        spec.read_only,
    )


def settings_table() -> dict[str, SettingSpec]:
    """Every kind's run settings, merged: name -> SettingSpec with the kinds that read it."""
    return _merge(_KINDS)


def build(settings: Mapping, fs: float) -> Excitation:
    """The excitation of run settings (`excitation` names the kind) at fs [Hz]."""
    cls = kind_class(settings["excitation"])
    return cls(fs, **cls.arguments(settings, fs))


def make_excitation(kind: str, fs: float, **params) -> Excitation:
    """Build an excitation by kind name from constructor keyword arguments, over the kind's
    ``defaults``; ValueError for an unknown kind, unknown or missing arguments.
    """
    cls = kind_class(kind)
    sig = inspect.signature(cls.__init__)
    accepted = [p for p in sig.parameters if p not in ("self", "fs")]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) for excitation '{cls.name}': {', '.join(unknown)} "
            f"(accepted: {', '.join(accepted)})"
        )
    kwargs = {**cls.defaults, **params}
    missing = [
        p
        for p in accepted
        if sig.parameters[p].default is inspect.Parameter.empty and p not in kwargs
    ]
    if missing:
        raise ValueError(f"excitation '{cls.name}' needs parameter(s): {', '.join(missing)}")
    return cls(fs, **kwargs)
