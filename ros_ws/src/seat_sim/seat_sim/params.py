"""Seat model parameters: one table of names, defaults, SI units, ranges and descriptions.

The same table declares the simulator node's ROS parameters, validates `simulate -p`, and
reads/writes the ROS 2 params YAML presets in the package's config/ folder. The paper's design
variables keep their names K1, C1, K2, C2 (SI: N/m, N s/m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

from seat_common.params_file import load_ros_parameters, write_params_file
from seat_common.settings import SettingSpec, check_setting, coerce, spec_table
from seat_common.topics import STANDARD_GRAVITY

FRICTION_MODES = ("none", "equivalent", "coulomb")
AIR_SPRING_MODELS = ("levelled", "constant")

_S = SettingSpec
# Defaults: the calibrated default seat (config/default_seat.yaml, `calibrate` on the paper's
# Table 1). Ranges are physical plausibility limits, not design bounds (Eq. 16 is narrower and
# lives in the optimizer).
PARAM_SPECS: dict[str, SettingSpec] = spec_table(
    _S("K1", 21660.0, "N/m", "air spring stiffness (paper K1)", 1.0e3, 1.0e6),
    _S("C1", 3598.0, "N s/m", "damper damping coefficient (paper C1)", 0.0, 1.0e5),
    _S("K2", 56470.0, "N/m", "cushion equivalent stiffness (paper K2)", 1.0e3, 1.0e6),
    _S("C2", 336.1, "N s/m", "cushion equivalent damping (paper C2)", 0.0, 2.0e4),
    _S(
        "frame_mass",
        27.0,
        "kg",
        "suspended seat frame mass m1 (frame, backrest, cushion pan)",
        1.0,
        200.0,
    ),
    _S("load_mass", 50.0, "kg", "test mass / occupant m2 resting on the cushion", 1.0, 300.0),
    _S("l1", 0.2, "m", "scissor bar segment above the crossing O", 0.01, 2.0),
    _S("l2", 0.2, "m", "scissor bar segment below the crossing O (lever arm of K1, C1)", 0.01, 2.0),
    _S(
        "suspension_height",
        0.215,
        "m",
        "vertical distance between lower and upper scissor pivots; sets alpha",
        0.005,
        2.0,
    ),
    _S("theta", 1.75, "rad", "damper mounting angle to the base plate", 0.0, math.pi),
    _S("mu", 0.1, "1", "friction coefficient at the sliding joint B", 0.0, 0.9),
    _S(
        "friction",
        "coulomb",
        "-",
        "friction model: coulomb (slider friction mu N, N from the scissor mechanics "
        "with gravity and the dynamic load; stick and slip), none (paper's original "
        "model), equivalent (paper's Eq. 11 linear friction damping)",
        choices=FRICTION_MODES,
    ),
    _S(
        "slider_load_share",
        0.5,
        "1",
        "share of the suspension load carried by the sliding joint (Eq. 5: 1/2)",
        0.0,
        1.0,
    ),
    _S(
        "presliding_displacement",
        1.0e-3,
        "m",
        "coulomb mode: relative travel at which slider friction is fully developed "
        "(stick stiffness = friction force / this)",
        1.0e-6,
        0.01,
    ),
    _S(
        "stroke",
        0.05,
        "m",
        "coulomb mode: suspension travel from mid-ride to an end stop",
        0.001,
        0.5,
    ),
    _S("buffer_stiffness", 2.0e5, "N/m", "coulomb mode: end-stop buffer stiffness", 0.0, 1.0e7),
    _S(
        "gravity",
        STANDARD_GRAVITY,
        "m/s^2",
        "gravitational acceleration (loads the slider)",
        0.0,
        20.0,
    ),
    _S(
        "air_spring",
        "levelled",
        "-",
        "air spring model: levelled (self-levelling, polytropic gas: K1 follows the load "
        "and the ride height), constant (K1 at every load and height, the paper's model)",
        choices=AIR_SPRING_MODELS,
    ),
    _S(
        "air_spring_area",
        6.4e-3,
        "m^2",
        "levelled air spring: effective area at the reference height",
        1.0e-4,
        0.1,
    ),
    _S(
        "air_spring_area_gradient",
        -0.016,
        "m^2/m",
        "levelled air spring: change of effective area per metre of spring extension "
        "(negative: the area shrinks as the spring extends, as in a convoluted bellows)",
        -1.0,
        1.0,
    ),
    _S(
        "polytropic_index",
        1.4,
        "1",
        "levelled air spring: polytropic index of the gas (1 isothermal, 1.4 adiabatic)",
        1.0,
        1.67,
    ),
    _S(
        "reference_load_mass",
        50.0,
        "kg",
        "load_mass at which K1 is the air spring's stiffness (levelled air spring)",
        1.0,
        300.0,
    ),
    _S(
        "reference_height",
        0.215,
        "m",
        "suspension_height at which K1 is the air spring's stiffness (levelled air spring)",
        0.005,
        2.0,
    ),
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
