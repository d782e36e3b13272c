"""Seat model parameters: one table of names, SI units, ranges and descriptions.

The same table declares the simulator node's ROS parameters, validates `simulate -p`,
and reads/writes the ROS 2 params YAML presets in the package's config/ folder.
The paper's design variables keep their names K1, C1, K2, C2 (SI: N/m, N s/m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

import yaml

FRICTION_MODES = ("none", "equivalent", "coulomb")
AIR_SPRING_MODELS = ("levelled", "constant")
STANDARD_GRAVITY = 9.80665  # m/s^2


@dataclass(frozen=True)
class ParamSpec:
    name: str
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None


# name -> spec; ranges are physical plausibility limits, not design bounds (Eq. 16 is
# narrower and lives in the optimizer).
PARAM_SPECS: dict[str, ParamSpec] = {
    s.name: s
    for s in (
        ParamSpec("K1", "N/m", "air spring stiffness (paper K1)", 1.0e3, 1.0e6),
        ParamSpec("C1", "N s/m", "damper damping coefficient (paper C1)", 0.0, 1.0e5),
        ParamSpec("K2", "N/m", "cushion equivalent stiffness (paper K2)", 1.0e3, 1.0e6),
        ParamSpec("C2", "N s/m", "cushion equivalent damping (paper C2)", 0.0, 2.0e4),
        ParamSpec(
            "frame_mass",
            "kg",
            "suspended seat frame mass m1 (frame, backrest, cushion pan)",
            1.0,
            200.0,
        ),
        ParamSpec("load_mass", "kg", "test mass / occupant m2 resting on the cushion", 1.0, 300.0),
        ParamSpec("l1", "m", "scissor bar segment above the crossing O", 0.01, 2.0),
        ParamSpec(
            "l2", "m", "scissor bar segment below the crossing O (lever arm of K1, C1)", 0.01, 2.0
        ),
        ParamSpec(
            "suspension_height",
            "m",
            "vertical distance between lower and upper scissor pivots; sets alpha",
            0.005,
            2.0,
        ),
        ParamSpec("theta", "rad", "damper mounting angle to the base plate", 0.0, math.pi),
        ParamSpec("mu", "1", "friction coefficient at the sliding joint B", 0.0, 0.9),
        ParamSpec(
            "friction",
            "-",
            "friction model: coulomb (slider friction mu N, N from the scissor mechanics "
            "with gravity and the dynamic load; stick and slip), none (paper's original "
            "model), equivalent (paper's Eq. 11 linear friction damping)",
            choices=FRICTION_MODES,
        ),
        ParamSpec(
            "slider_load_share",
            "1",
            "share of the suspension load carried by the sliding joint (Eq. 5: 1/2)",
            0.0,
            1.0,
        ),
        ParamSpec(
            "presliding_displacement",
            "m",
            "coulomb mode: relative travel at which slider friction is fully developed "
            "(stick stiffness = friction force / this)",
            1.0e-6,
            0.01,
        ),
        ParamSpec(
            "stroke",
            "m",
            "coulomb mode: suspension travel from mid-ride to an end stop",
            0.001,
            0.5,
        ),
        ParamSpec("buffer_stiffness", "N/m", "coulomb mode: end-stop buffer stiffness", 0.0, 1.0e7),
        ParamSpec("gravity", "m/s^2", "gravitational acceleration (loads the slider)", 0.0, 20.0),
        ParamSpec(
            "air_spring",
            "-",
            "air spring model: levelled (self-levelling, polytropic gas: K1 follows the load "
            "and the ride height), constant (K1 at every load and height, the paper's model)",
            choices=AIR_SPRING_MODELS,
        ),
        ParamSpec(
            "air_spring_area",
            "m^2",
            "levelled air spring: effective area at the reference height",
            1.0e-4,
            0.1,
        ),
        ParamSpec(
            "air_spring_area_gradient",
            "m^2/m",
            "levelled air spring: change of effective area per metre of spring extension "
            "(negative: the area shrinks as the spring extends, as in a convoluted bellows)",
            -1.0,
            1.0,
        ),
        ParamSpec(
            "polytropic_index",
            "1",
            "levelled air spring: polytropic index of the gas (1 isothermal, 1.4 adiabatic)",
            1.0,
            1.67,
        ),
        ParamSpec(
            "reference_load_mass",
            "kg",
            "load_mass at which K1 is the air spring's stiffness (levelled air spring)",
            1.0,
            300.0,
        ),
        ParamSpec(
            "reference_height",
            "m",
            "suspension_height at which K1 is the air spring's stiffness (levelled air spring)",
            0.005,
            2.0,
        ),
    )
}


@dataclass(frozen=True)
class SeatParams:
    """All seat model parameters in SI. Defaults are the calibrated default seat
    (config/default_seat.yaml, produced by `calibrate` on the paper's Table 1)."""

    K1: float = 21660.0
    C1: float = 3598.0
    K2: float = 56470.0
    C2: float = 336.1
    frame_mass: float = 27.0
    load_mass: float = 50.0
    l1: float = 0.2
    l2: float = 0.2
    suspension_height: float = 0.215
    theta: float = 1.75
    mu: float = 0.1
    friction: str = "coulomb"
    slider_load_share: float = 0.5
    presliding_displacement: float = 1.0e-3
    stroke: float = 0.05
    buffer_stiffness: float = 2.0e5
    gravity: float = STANDARD_GRAVITY
    air_spring: str = "levelled"
    air_spring_area: float = 6.4e-3
    air_spring_area_gradient: float = -0.016
    polytropic_index: float = 1.4
    reference_load_mass: float = 50.0
    reference_height: float = 0.215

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
    spec = PARAM_SPECS.get(name)
    if spec is None:
        raise ValueError(f"unknown seat parameter '{name}' (known: {', '.join(PARAM_SPECS)})")
    if spec.choices is not None:
        if value not in spec.choices:
            raise ValueError(f"{name} must be one of {', '.join(spec.choices)}, got {value!r}")
        return
    check_number(name, value, spec.unit, spec.minimum, spec.maximum)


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
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} = {value:g} {unit} is below its minimum {minimum:g}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} = {value:g} {unit} is above its maximum {maximum:g}")


def parse_value(name: str, text: str):
    """Parse a `-p NAME=VALUE` string to the parameter's type."""
    spec = PARAM_SPECS.get(name)
    if spec is None:
        raise ValueError(f"unknown seat parameter '{name}' (known: {', '.join(PARAM_SPECS)})")
    if spec.choices is not None:
        return text
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{name} must be a number [{spec.unit}], got {text!r}") from None


def load_params_yaml(path: str | Path, node_name: str | None = None) -> dict:
    """Seat parameters from a ROS 2 params YAML file (`node: ros__parameters: ...`).

    Only the keys that are seat parameters; `load_ros_parameters` returns them all.
    """
    return {k: v for k, v in load_ros_parameters(path, node_name).items() if k in PARAM_SPECS}


def load_ros_parameters(path: str | Path, node_name: str | None = None) -> dict:
    """All `ros__parameters` of a params file, for one node or the wildcard `/**`."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read params file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ValueError(
            f"params file {path} is not valid YAML: {str(exc).splitlines()[0]}"
        ) from None
    if not isinstance(doc, dict):
        raise ValueError(f"params file {path} has no node sections")
    merged: dict = {}
    for key, section in doc.items():
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise ValueError(f"params file {path}: section '{key}' has no ros__parameters")
        name = str(key).lstrip("/")
        if node_name is None or name in ("**", node_name) or name.endswith("/" + node_name):
            merged.update(section["ros__parameters"] or {})
    return merged


def save_params_yaml(
    path: str | Path,
    params: SeatParams,
    node_name: str = "/**",
    extra: dict | None = None,
    header: str = "",
) -> None:
    """Write a ROS 2 params YAML preset holding every seat parameter (and `extra`)."""
    values = params.to_dict()
    if extra:
        values.update(extra)
    text = "".join(f"# {line}\n" for line in header.splitlines())
    text += yaml.safe_dump({node_name: {"ros__parameters": values}}, sort_keys=False)
    Path(path).write_text(text)


def params_from_mapping(values: dict, base: SeatParams | None = None) -> SeatParams:
    """Build SeatParams from a name->value mapping, validating every entry."""
    base = base or SeatParams()
    clean = {}
    for name, value in values.items():
        if isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        check_value(name, value)
        clean[name] = value
    return base.replace(**clean)
