"""`OptimizerConfig`: one validated, immutable set of the optimizer settings table; the
named presets (override sets of the defaults) and config files.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from seat_common.params_file import is_params_document, load_yaml, node_sections, parameters_for

from .presets import IMPROVED_OVERRIDES, PRESETS
from .settings import check_settings, default_settings

__all__ = [
    "IMPROVED_OVERRIDES",
    "PRESETS",
    "OptimizerConfig",
    "config_file_values",
    "load_config_file",
]


class OptimizerConfig(Mapping[str, Any]):
    """One validated, immutable set of every optimizer setting (OPTIMIZER_SETTINGS has the
    units, ranges and descriptions); a setting reads as an attribute (``config.samples``).
    Construction validates: a bad or absurd value raises ValueError with a reason. The
    settings given are taken as set explicitly; the others come from their pipeline
    (`pipeline`, auto: the problem's own, presets.PIPELINES), then the table's defaults:
    ``OptimizerConfig(problem="paper")`` runs the paper's GA-BP pipeline.
    """

    __slots__ = ("_values",)

    def __init__(self, **values: Any) -> None:
        object.__setattr__(self, "_values", check_settings(values))

    def __getattr__(self, name: str) -> Any:
        if name == "_values":
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"no optimizer setting {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("an OptimizerConfig is immutable: use replace()")

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, OptimizerConfig) and self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(self._values.items()))

    def __repr__(self) -> str:
        base = default_settings()
        changed = ", ".join(f"{k}={v!r}" for k, v in self._values.items() if base.get(k) != v)
        return f"OptimizerConfig({changed})"

    def __reduce__(self):
        return (OptimizerConfig.from_mapping, (dict(self._values),))

    def to_dict(self) -> dict:
        return dict(self._values)

    def replace(self, **changes: Any) -> OptimizerConfig:
        return OptimizerConfig.from_mapping({**self._values, **changes})

    @classmethod
    def from_mapping(cls, values: Mapping) -> OptimizerConfig:
        """From a name -> value mapping (unknown names, bad types and ranges refused)."""
        return cls(**dict(values))

    @classmethod
    def preset(cls, name: str, **changes: Any) -> OptimizerConfig:
        """A named override set of the defaults (PRESETS), with `changes` on top."""
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})")
        return cls.from_mapping({**PRESETS[name], **changes})

    @classmethod
    def improved(cls, **changes: Any) -> OptimizerConfig:
        """GP surrogate with infill at the paper's budget of true simulations (the defaults'
        pipeline; on the paper problem too).
        """
        return cls.preset("improved", **changes)


def load_config_file(path: str | Path, node_name: str = "optimizer") -> OptimizerConfig:
    """A config from YAML: a flat mapping of settings, or a ROS 2 params file
    (``<node or /**>: ros__parameters: {...}``). ValueError with a reason.
    """
    return OptimizerConfig.from_mapping(config_file_values(path, node_name))


def config_file_values(path: str | Path, node_name: str = "optimizer") -> dict:
    """The settings a config file sets (as written: no defaults, no pipeline filled in);
    ValueError with a reason when the file cannot be read or is no mapping.
    """
    doc = load_yaml(path, "config")
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ValueError(f"config {path} must be a mapping of settings")
    if is_params_document(doc):
        doc = parameters_for(node_sections(doc, f"config {path}"), node_name)
    return dict(doc)
