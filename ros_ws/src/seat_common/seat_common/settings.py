"""One schema for every declared setting (seat parameters, run, analysis, optimizer and node
settings): name, default, unit, range, description; the tables as package-data YAML files
(`load_specs`); checks and parsing with one-line reasons.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources

from .params_file import load_yaml

Value = bool | int | float | str


@dataclass(frozen=True)
class SettingSpec:
    """One setting: its default fixes the type (bool, int, float or str)."""

    name: str
    default: Value
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None
    kinds: tuple[str, ...] = ()  # excitation kinds that use it; () = not an excitation setting
    read_only: bool = False


Specs = Mapping[str, SettingSpec]


# a settings file's `type`: the ROS 2 parameter type names (generate_parameter_library's)
TYPES: dict[str, type] = {"bool": bool, "int": int, "double": float, "string": str}
_FIELDS = {f.name for f in fields(SettingSpec)} - {"name"}
_REQUIRED = ("default", "unit", "description")


def load_specs(
    package: str, resource: str, computed: Mapping[str, Mapping[str, object]] | None = None
) -> dict[str, SettingSpec]:
    """name -> SettingSpec of a settings file: the YAML `resource` of `package` (package data),
    in the file's order. A setting is a mapping of its fields, as generate_parameter_library
    declares a ROS 2 parameter: `type` (bool, int, double or string; the default must be one),
    `default`, `unit`, `description` and, where they apply, `minimum`, `maximum`, `choices`,
    `read_only` (scalars typed as rcl types them). `computed`: by setting name, the fields
    that code gives (a registry's names as choices, a constant the code also uses as default);
    the file leaves them out. ValueError naming the file and the setting.
    """
    where = f"settings file {package}/{resource}"
    with resources.as_file(resources.files(package) / resource) as path:
        doc = load_yaml(path, "settings file")
    if not isinstance(doc, dict):
        raise ValueError(f"{where} must map setting names to their fields")
    given = dict(computed or {})
    unknown = sorted(set(given) - set(doc))
    if unknown:
        raise ValueError(f"{where} has no setting {', '.join(unknown)} (fields given in code)")
    return {
        name: _file_spec(name, entry, given.get(name, {}), f"{where}, setting '{name}'")
        for name, entry in doc.items()
    }


def _file_spec(name: str, entry, computed: Mapping[str, object], where: str) -> SettingSpec:
    if not isinstance(entry, dict):
        raise ValueError(f"{where} must be a mapping of its fields")
    twice = sorted(set(entry) & set(computed))
    if twice:
        raise ValueError(f"{where}: {', '.join(twice)} given in the file and in code")
    values = {**entry, **computed}
    type_name = values.pop("type", None)
    if type_name not in TYPES:
        raise ValueError(f"{where}: type must be one of {', '.join(TYPES)}, got {type_name!r}")
    unknown = sorted(set(values) - _FIELDS)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {', '.join(unknown)}")
    missing = [f for f in _REQUIRED if f not in values]
    if missing:
        raise ValueError(f"{where}: no {', '.join(missing)}")
    if type(values["default"]) is not TYPES[type_name]:
        raise ValueError(f"{where}: default {values['default']!r} is not a {type_name}")
    for text in ("unit", "description"):
        if not isinstance(values[text], str):
            raise ValueError(f"{where}: {text} must be a string, got {values[text]!r}")
    for bound in ("minimum", "maximum"):
        value = values.get(bound)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ValueError(f"{where}: {bound} must be a number, got {value!r}")
    for names in ("choices", "kinds"):
        if values.get(names) is None:
            continue
        if not all(isinstance(v, str) for v in values[names]):
            raise ValueError(f"{where}: {names} must be strings (quote y, n, on, ...)")
        values[names] = tuple(values[names])
    return SettingSpec(name, **values)


def defaults(specs: Specs) -> dict:
    """name -> default of every setting of the table."""
    return {name: spec.default for name, spec in specs.items()}


def check_number(
    name: str, value, unit: str, minimum: float | None, maximum: float | None, integer: bool = False
) -> None:
    """Raise ValueError with a one-line reason unless `value` is a finite number in range."""
    numeric = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, numeric):
        what = "an integer" if integer else "a number"
        raise ValueError(f"{name} must be {what} [{unit}], got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    quantity = f"{value:g}" if unit in ("", "-", "1") else f"{value:g} {unit}"  # "1": ratio
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} = {quantity} is below its minimum {minimum:g}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} = {quantity} is above its maximum {maximum:g}")


def _spec(name: str, specs: Specs, what: str) -> SettingSpec:
    spec = specs.get(name)
    if spec is None:
        raise ValueError(f"unknown {what} '{name}' (known: {', '.join(specs)})")
    return spec


def check_setting(name: str, value, specs: Specs, what: str = "setting") -> None:
    """Raise ValueError with a one-line reason if `value` is not valid for setting `name`
    of the table `specs` (`what` names the kind of setting in the message).
    """
    spec = _spec(name, specs, what)
    kind = type(spec.default)
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a string, got {value!r}")
        if spec.choices is not None and value not in spec.choices:
            raise ValueError(f"{name} must be one of {', '.join(spec.choices)}, got {value!r}")
        return
    check_number(name, value, spec.unit, spec.minimum, spec.maximum, integer=kind is int)


def coerce(name: str, value, specs: Specs):
    """An integer given for a float setting, as a float (how a ROS double takes `5`)."""
    spec = specs.get(name)
    if (
        spec is not None
        and isinstance(spec.default, float)
        and isinstance(value, int)
        and not isinstance(value, bool)
    ):
        return float(value)
    return value


def merge_settings(values: Mapping, specs: Specs, label: str) -> dict:
    """The defaults of the table `specs` updated with `values`, each one checked (an integer
    is taken for a float setting); ValueError naming the first bad one.
    """
    merged = defaults(specs)
    for name, value in values.items():
        if name not in specs:
            raise ValueError(f"unknown {label} setting '{name}'")
        value = coerce(name, value, specs)
        check_setting(name, value, specs)
        merged[name] = value
    return merged


def parse_setting(name: str, text: str, specs: Specs, what: str = "setting"):
    """Parse a command-line string to the setting's type (check it with `check_setting`)."""
    spec = _spec(name, specs, what)
    kind = type(spec.default)
    if kind is bool:
        low = text.strip().lower()
        if low not in ("true", "false"):
            raise ValueError(f"{name} must be true or false, got {text!r}")
        return low == "true"
    if kind is str:
        return text
    try:
        return int(text) if kind is int else float(text)
    except ValueError:
        raise ValueError(f"{name} must be a number [{spec.unit}], got {text!r}") from None


def parse_overrides(items: list[str], specs: Specs, what: str = "setting") -> dict:
    """`-p NAME=VALUE` items of a command line -> {name: typed value}; ValueError (one
    line) for a malformed item, a repeated or unknown name, or a value of the wrong type.
    """
    values: dict = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"-p expects NAME=VALUE, got {item!r}")
        if name in values:
            raise ValueError(f"-p {name} given twice")
        try:
            values[name] = parse_setting(name, text.strip(), specs, what)
        except ValueError as exc:
            raise ValueError(f"-p {item}: {exc}") from None
    return values
