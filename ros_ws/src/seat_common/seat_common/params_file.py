"""ROS 2 params YAML files (`node: ros__parameters: {...}`), read and written as rcl does.

Parsed as YAML 1.2 (ruamel.yaml); every unquoted scalar is then typed by rcl_yaml_param_parser's
rules (parse.c get_value): bool words (true/yes/on, false/no/off, ...), then a C integer
(strtol base 0), then a C double (strtod), else a string; quoted scalars are strings. So
`K1: 4.0e4` is the double 40000.0 here as it is for a node. Nested mappings inside
ros__parameters are parameter namespaces (`a: {b: 1}` is `a.b`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import yaml

PARAMS_KEY = "ros__parameters"
WILDCARD = "**"

_TRUE = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_INT = re.compile(r"[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)")
_DEC = r"(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?"
_HEX = r"0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)([pP][+-]?\d+)?"
_FLOAT = re.compile(rf"[+-]?({_DEC}|{_HEX}|inf|infinity|nan)", re.IGNORECASE)
_YAML_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan}
for _word in (".inf", ".Inf", ".INF"):
    _YAML_SPECIAL[_word] = _YAML_SPECIAL["+" + _word] = math.inf
    _YAML_SPECIAL["-" + _word] = -math.inf
_INT64 = 2**63


def scalar_value(text: str, quoted: bool = False) -> bool | int | float | str:
    """The parameter value of one YAML scalar, typed the way rcl types it."""
    if quoted:
        return text
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INT.fullmatch(text):
        sign = -1 if text[0] == "-" else 1
        digits = text.lstrip("+-")
        base = 16 if digits[:2] in ("0x", "0X") else 8 if digits[0] == "0" else 10
        value = sign * int(digits, base)
        if -_INT64 <= value < _INT64:
            return value
    special = _YAML_SPECIAL.get(text)
    if special is not None:
        return special
    if _FLOAT.fullmatch(text):
        body = text.lstrip("+-")
        value = float.fromhex(body) if body[:2] in ("0x", "0X") else float(body)
        return -value if text[0] == "-" else value
    return text


def _rcl_text(value: str) -> bool:
    """True if rcl reads the plain scalar `value` back as this string."""
    return value != "" and scalar_value(value) == value and value.strip() == value


def _node_value(node, where: str):
    """A composed ruamel node as plain Python data (scalars typed by `scalar_value`)."""
    from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

    if isinstance(node, ScalarNode):
        if node.value == "" and node.style is None:
            return None  # an empty value (rcl: "No value")
        return scalar_value(node.value, quoted=node.style in ("'", '"'))
    if isinstance(node, SequenceNode):
        return [_node_value(item, where) for item in node.value]
    if isinstance(node, MappingNode):
        out = {}
        for key, value in node.value:
            name = str(_node_value(key, where))
            if name in out:  # YAML 1.2 (3.2.1.1): keys are unique; last-wins would hide one
                line = key.start_mark.line + 1
                raise ValueError(f"{where}: duplicate key '{name}' (line {line})")
            out[name] = _node_value(value, where)
        return out
    raise ValueError(f"{where}: unsupported YAML node {type(node).__name__}")


def load_yaml(path: str | Path, what: str = "params file"):
    """The YAML document of `path` (None if empty), scalars typed as rcl types them;
    ValueError with a one-line reason (`what` names the file in it).
    """
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{what} {path} is not UTF-8 text") from None
    try:
        node = YAML(typ="safe", pure=True).compose(text)
    except YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).split("\n")[0]
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise ValueError(f"{what} {path} is not valid YAML: {problem}{where}") from None
    return None if node is None else _node_value(node, f"{what} {path}")


def _flatten(values, prefix: str, where: str) -> dict:
    """ros__parameters with parameter namespaces as dotted names."""
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise ValueError(f"{where}: ros__parameters must be a mapping")
    out = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + ".", where))
        elif value is None:
            raise ValueError(f"{where}: parameter '{name}' has no value")
        elif isinstance(value, list) and (
            any(isinstance(v, list | dict) or v is None for v in value)
            or len({type(v) for v in value}) > 1
        ):
            raise ValueError(f"{where}: parameter '{name}' must be a list of one scalar type")
        else:
            out[name] = value
    return out


def is_params_document(doc) -> bool:
    """True if `doc` (from load_yaml) has at least one node section with ros__parameters."""
    return isinstance(doc, dict) and any(_has_params(v) for v in doc.values())


def _has_params(section) -> bool:
    return isinstance(section, dict) and (
        PARAMS_KEY in section or any(_has_params(v) for v in section.values())
    )


def node_sections(doc, where: str) -> dict[str, dict]:
    """Node name (as written; nested namespace keys joined to '/ns/node') -> its parameters,
    for every section of a params document; ValueError for a section without ros__parameters.
    """
    if not isinstance(doc, dict):
        raise ValueError(f"{where} has no node sections")
    sections: dict[str, dict] = {}

    def visit(mapping: dict, prefix: str) -> None:
        for key, section in mapping.items():
            name = f"/{prefix.strip('/')}/{key.strip('/')}" if prefix else key
            if not isinstance(section, dict):
                raise ValueError(f"{where}: section '{name}' has no {PARAMS_KEY}")
            if PARAMS_KEY in section:
                extra = set(section) - {PARAMS_KEY}
                if extra:
                    raise ValueError(
                        f"{where}: section '{name}' has keys beside {PARAMS_KEY}: "
                        f"{', '.join(sorted(extra))}"
                    )
                params = _flatten(section[PARAMS_KEY], "", f"{where}, section '{name}'")
                sections[name] = {**sections.get(name, {}), **params}
            elif section:
                visit(section, name)
            else:
                raise ValueError(f"{where}: section '{name}' has no {PARAMS_KEY}")

    visit(doc, "")
    return sections


def matches(section: str, node_name: str | None) -> bool:
    """True if a section named `section` applies to a node `node_name` (its name or its
    fully qualified name; None: any node): `/**`, the same name, or a name ending in it.
    """
    if node_name is None:
        return True
    name, node = section.strip("/"), node_name.strip("/")
    return name in (WILDCARD, node) or name.endswith("/" + node) or node.endswith("/" + name)


def parameters_for(sections: dict[str, dict], node_name: str | None) -> dict:
    """The parameters a node gets from `sections`, later sections overriding earlier ones."""
    merged: dict = {}
    for name, params in sections.items():
        if matches(name, node_name):
            merged.update(params)
    return merged


def load_ros_parameters(
    path: str | Path, node_name: str | None = None, what: str = "params file"
) -> dict:
    """All `ros__parameters` of a params file for one node (or every section)."""
    where = f"{what} {Path(path)}"
    return parameters_for(node_sections(load_yaml(path, what), where), node_name)


class _Dumper(yaml.SafeDumper):
    """Quotes every string rcl would not read back as that string ('yes', '4e4', '')."""


def _represent_str(dumper: yaml.SafeDumper, value: str):
    style = None if _rcl_text(value) else "'"
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _represent_str)


def params_text(sections: dict[str, dict], header: str = "") -> str:
    """A params file holding `sections` (node name -> parameters), with a `#` header."""
    doc = {name: {PARAMS_KEY: dict(params)} for name, params in sections.items()}
    text = "".join(f"# {line}\n" for line in header.splitlines())
    return text + yaml.dump(doc, Dumper=_Dumper, sort_keys=False)


def write_params_file(path: str | Path, sections: dict[str, dict], header: str = "") -> None:
    """Write `params_text(sections, header)` to `path`."""
    Path(path).write_text(params_text(sections, header), encoding="utf-8")
