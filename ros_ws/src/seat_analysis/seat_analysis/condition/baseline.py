"""A seat's baseline: an analyze_bag JSON of the healthy seat, or a calibrated seat YAML
(ROS 2 params file with the seat parameters).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from seat_common.params_file import load_ros_parameters

RESPONSE_KEYS = ("resonance_frequency_hz", "damping_ratio", "peak_transmissibility")
IDENTIFIED = ("K1", "C1")


@dataclass
class Baseline:
    """What the running seat is compared with.

    kind "analysis" (an analyze_bag JSON: its measured response; `seat` its identified seat
    when that JSON was made with a baseline) or "seat" (a seat YAML: the response is the
    model's under the same input). reference: K1, C1 to compare identified values with.
    """

    source: str
    kind: str
    response: dict = field(default_factory=dict)  # RESPONSE_KEYS -> value (NaN: unknown)
    seat: dict | None = None
    reference: dict = field(default_factory=dict)


def _number(doc: dict, key: str, where: str) -> float:
    value = doc.get(key)
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"baseline {where}: '{key}' must be a number, got {value!r}")
    return float(value)


def _from_json(path: Path) -> Baseline:
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"baseline {path} is not JSON: {exc.msg} (line {exc.lineno})") from None
    if not isinstance(doc, dict) or not any(k in doc for k in RESPONSE_KEYS):
        raise ValueError(f"baseline {path} is not an analyze_bag JSON (no {RESPONSE_KEYS[0]})")
    response = {k: _number(doc, k, str(path)) for k in RESPONSE_KEYS}
    cond = doc.get("condition")
    if not isinstance(cond, dict):
        cond = {}
    seat = cond.get("seat")
    if not isinstance(seat, dict):
        seat = None
    estimate = cond.get("estimate")
    if not isinstance(estimate, dict):
        estimate = {}
    reference = {k: _number(estimate, k, str(path)) for k in IDENTIFIED}
    if seat is None or not all(math.isfinite(v) for v in reference.values()):
        seat, reference = None, {}
    return Baseline(str(path), "analysis", response, seat, reference)


def _from_yaml(path: Path) -> Baseline:
    seat = load_ros_parameters(path, what="baseline")
    missing = [k for k in IDENTIFIED if k not in seat]
    if missing:
        raise ValueError(f"baseline {path} names no {' or '.join(missing)}: not a seat YAML")
    reference = {}
    for k in IDENTIFIED:
        v = seat[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise ValueError(f"baseline {path}: {k} must be a positive number, got {v!r}")
        reference[k] = float(v)
    return Baseline(
        str(path), "seat", dict.fromkeys(RESPONSE_KEYS, math.nan), dict(seat), reference
    )


def load_baseline(path: str | Path) -> Baseline:
    """The baseline in `path` (.json: analyze_bag JSON; .yaml/.yml: seat params);
    ValueError with one line.
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"baseline {p} does not exist or is not a file")
    suffix = p.suffix.lower()
    if suffix == ".json":
        return _from_json(p)
    if suffix in (".yaml", ".yml"):
        return _from_yaml(p)
    raise ValueError(f"baseline {p}: give an analyze_bag .json or a seat .yaml")
