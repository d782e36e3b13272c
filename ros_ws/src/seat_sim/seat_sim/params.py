"""Seat model parameters: one table of names, defaults, SI units, ranges and descriptions.

The table (params.yaml) declares the simulator node's ROS parameters, validates `simulate -p`,
and reads/writes the ROS 2 params YAML presets in the package's config/ folder. The paper's design
variables keep their names K1, C1, K2, C2 (SI: N/m, N s/m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

from seat_common.params_file import load_ros_parameters, write_params_file
from seat_common.settings import SettingSpec, check_setting, coerce, load_specs
from seat_common.topics import STANDARD_GRAVITY

FRICTION_MODES = ("none", "equivalent", "coulomb")

# params.yaml. Defaults: the calibrated default seat (config/default_seat.yaml, `calibrate` on
# the paper's Table 1). Ranges are physical plausibility limits, not design bounds (Eq. 16 is
# narrower and lives in the optimizer).
PARAM_SPECS: dict[str, SettingSpec] = load_specs(
    "seat_sim",
    "params.yaml",
    {"gravity": {"default": STANDARD_GRAVITY}, "friction": {"choices": FRICTION_MODES}},
)


def _default(name: str):
    return PARAM_SPECS[name].default


@dataclass(frozen=True)
class SeatParams:
    """All seat model parameters in SI; defaults, units and ranges from PARAM_SPECS."""

    K1: float = _default("K1")
    C1: float = _default("C1")
    K2: float = _default("K2")
    C2: float = _default("C2")
    frame_mass: float = _default("frame_mass")
    load_mass: float = _default("load_mass")
    l1: float = _default("l1")
    l2: float = _default("l2")
    suspension_height: float = _default("suspension_height")
    theta: float = _default("theta")
    mu: float = _default("mu")
    friction: str = _default("friction")
    slider_load_share: float = _default("slider_load_share")
    presliding_displacement: float = _default("presliding_displacement")
    stroke: float = _default("stroke")
    buffer_stiffness: float = _default("buffer_stiffness")
    gravity: float = _default("gravity")
    air_spring: str = _default("air_spring")
    air_spring_area: float = _default("air_spring_area")
    air_spring_area_gradient: float = _default("air_spring_area_gradient")
    polytropic_index: float = _default("polytropic_index")
    reference_load_mass: float = _default("reference_load_mass")
    reference_height: float = _default("reference_height")

    def __post_init__(self):
        for f in fields(self):
            check_value(f.name, getattr(self, f.name))
        if self.suspension_height >= self.l1 + self.l2:
            raise ValueError(
                f"suspension_height {self.suspension_height:g} m must be below l1+l2 = "
                f"{self.l1 + self.l2:g} m"
            )
        alpha = math.asin(self.suspension_height / (self.l1 + self.l2))
        if self.mu * math.tan(alpha) >= 0.95:
            raise ValueError("mu*tan(alpha) >= 0.95: the scissor would self-lock")
        if self.air_spring == "levelled":
            from .air_spring import state

            state(self)  # refuses a spring without a positive area, volume or stiffness

    def replace(self, **changes) -> SeatParams:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def alpha(self) -> float:
        """Scissor angle [rad] from the suspension height."""
        return math.asin(self.suspension_height / (self.l1 + self.l2))


def check_value(name: str, value) -> None:
    """Raise ValueError with a one-line reason if `value` is not valid for `name`."""
    check_setting(name, value, PARAM_SPECS, "seat parameter")


def load_params_yaml(path: str | Path, node_name: str | None = None) -> dict:
    """Seat parameters from a ROS 2 params YAML file (`node: ros__parameters: ...`).

    Only the keys that are seat parameters; `load_ros_parameters` returns them all.
    """
    return {k: v for k, v in load_ros_parameters(path, node_name).items() if k in PARAM_SPECS}


def save_params_yaml(
    path: str | Path,
    params: SeatParams,
    node_name: str = "/**",
    extra: dict | None = None,
    header: str = "",
) -> None:
    """Write a ROS 2 params YAML preset holding every seat parameter (and `extra`)."""
    write_params_file(path, {node_name: {**params.to_dict(), **(extra or {})}}, header)


def params_from_mapping(values: dict, base: SeatParams | None = None) -> SeatParams:
    """Build SeatParams from a name->value mapping, validating every entry."""
    base = base or SeatParams()
    clean = {}
    for name, value in values.items():
        value = coerce(name, value, PARAM_SPECS)
        check_value(name, value)
        clean[name] = value
    return base.replace(**clean)


if [f.name for f in fields(SeatParams)] != list(PARAM_SPECS):
    raise RuntimeError("SeatParams fields and PARAM_SPECS disagree")
