"""Daily exposure (ISO 2631-1 Annex B, Directive 2002/44/EC): A(8), the daily VDV, the action
and limit values and the exposure time that reaches them, at the analyze_bag JSON's
``exposure`` object. The axes: the analysed seat stream as z (Wk, k = 1) and, with
``exposure_axes = xyz``, the seat's x and y (Wd, k = 1.4); the highest axis counts.
"""

from __future__ import annotations

import functools
import math

from seat_common.settings import SettingSpec, load_specs

from .. import exposure as ex
from .registry import Metric, metric, register

# exposure.yaml; the defaults of the Directive's values: seat_analysis.exposure's constants
_SETTINGS = load_specs(
    "seat_analysis.metrics",
    "exposure.yaml",
    {
        "a8_action_mps2": {"default": ex.A8_ACTION_MPS2},
        "a8_limit_mps2": {"default": ex.A8_LIMIT_MPS2},
        "vdv_action_mps175": {"default": ex.VDV_ACTION_MPS175},
        "vdv_limit_mps175": {"default": ex.VDV_LIMIT_MPS175},
    },
)
DAILY_EXPOSURE_H = _SETTINGS["daily_exposure_h"]
A8_ACTION = _SETTINGS["a8_action_mps2"]
A8_LIMIT = _SETTINGS["a8_limit_mps2"]
VDV_ACTION = _SETTINGS["vdv_action_mps175"]
VDV_LIMIT = _SETTINGS["vdv_limit_mps175"]
VALUES = (A8_ACTION, A8_LIMIT, VDV_ACTION, VDV_LIMIT)


def _exposure(name, unit, description, key, label, fmt=".4g", settings=()):
    """Decorator: a pair metric at ``exposure.<key>`` of the analyze_bag JSON."""
    return metric(
        name,
        unit,
        description,
        "pair",
        json_key=f"exposure.{key}",
        label=label,
        fmt=fmt,
        settings=settings,
    )


def _of_dominant(kind: str, missing: float | str | None = math.nan):
    """Decorator: compute from (axis, values) of the axis with the highest `kind` ("aw" or
    "vdv"; exposure.dominant); `missing` without a weighted axis.
    """

    def wrap(fn):
        @functools.wraps(fn)
        def compute(result, settings):
            top = ex.dominant(result, kind)
            return missing if top is None else fn(*top, settings)

        return compute

    return wrap


@_exposure(
    "daily_exposure_h",
    "h",
    "daily exposure duration T the exposure values are computed for",
    "daily_exposure_h",
    "exposure T",
    settings=(DAILY_EXPOSURE_H,),
)
def daily_exposure_h(result, settings) -> float:
    return float(settings["daily_exposure_h"])


@_exposure(
    "a8",
    "m/s^2",
    "daily exposure A(8) = k a_w sqrt(T / 8 h), highest axis (ISO 2631-1 Annex B.2)",
    "a8_mps2",
    "A(8)",
    ".4f",
)
@_of_dominant("aw")
def a8(axis, v, settings) -> float:
    return ex.a8(v["aw"], settings["daily_exposure_h"])


@_exposure(
    "a8_axis",
    "-",
    "the axis giving A(8) (z, x or y; n/a without a weighted axis)",
    "a8_axis",
    "A(8) axis",
)
@_of_dominant("aw", missing=None)
def a8_axis(axis, v, settings) -> str:
    return axis


@_exposure(
    "vdv_measured",
    "m/s^1.75",
    "k VDV of the measured record, highest axis (ISO 2631-1 Eq. 8)",
    "vdv_measured_mps175",
    "VDV measured",
    ".3f",
)
@_of_dominant("vdv")
def vdv_measured(axis, v, settings) -> float:
    return v["vdv"]


@_exposure(
    "measured_exposure_s",
    "s",
    "duration of the weighted record the exposure is measured over",
    "measured_s",
    "measured",
    ".6g",
)
@_of_dominant("vdv")
def measured_exposure_s(axis, v, settings) -> float:
    return v["measured_s"]


@_exposure(
    "vdv_day",
    "m/s^1.75",
    "daily VDV = VDV_meas (T / T_meas)^(1/4), highest axis (ISO 2631-1 Annex B.3)",
    "vdv_mps175",
    "VDV daily",
    ".3f",
)
@_of_dominant("vdv")
def vdv_day(axis, v, settings) -> float:
    return ex.vdv_day(v["vdv"], v["measured_s"], settings["daily_exposure_h"])


# the two levels of the Directive: name, article, abbreviation, the A(8) and VDV values
LEVELS = (
    ("action", "an", "EAV", A8_ACTION, VDV_ACTION),
    ("limit", "a", "ELV", A8_LIMIT, VDV_LIMIT),
)


def _exceeded_metric(level: str, abbr: str, a8_value: SettingSpec, vdv_value: SettingSpec):
    def compute(result, settings) -> bool | None:
        a, v = result.a8, result.vdv_day
        if not (math.isfinite(a) and math.isfinite(v)):
            return None
        return bool(a >= settings[a8_value.name] or v >= settings[vdv_value.name])

    name = f"{abbr.lower()}_exceeded"
    return Metric(
        name,
        "-",
        f"A(8) or the daily VDV at or above its exposure {level} value",
        "pair",
        compute,
        json_key=f"exposure.{name}",
        label=f"{abbr} exceeded",
        settings=(a8_value, vdv_value),
    )


def _hours_to_metric(level: str, article: str, a8_value: SettingSpec, vdv_value: SettingSpec):
    def compute(result, settings) -> float:
        """The shorter daily exposure reaching either value at the current level [h]."""
        axes = ex.axis_values(result)
        if not axes:
            return math.nan
        a8_limit, vdv_limit = settings[a8_value.name], settings[vdv_value.name]
        times = [ex.hours_to_a8(v["aw"], a8_limit) for v in axes.values()]
        times += [ex.hours_to_vdv(v["vdv"], v["measured_s"], vdv_limit) for v in axes.values()]
        return min(times)

    name = f"time_to_{level}_h"
    return Metric(
        name,
        "h",
        f"daily exposure time at the current level that reaches {article} {level} value "
        "(A(8) or VDV)",
        "pair",
        compute,
        json_key=f"exposure.{name}",
        label=f"to {level}",
        fmt=".4g",
    )


for _level, _article, _abbr, _a8, _vdv in LEVELS:
    register(_exceeded_metric(_level, _abbr, _a8, _vdv))


@_exposure(
    "exposure_status",
    "-",
    "OK below the action values, WARN at an action value, ERROR at a limit value",
    "status",
    "exposure",
)
def exposure_status(result, settings) -> str | None:
    if result.elv_exceeded is None:
        return None
    return "ERROR" if result.elv_exceeded else "WARN" if result.eav_exceeded else "OK"


for _level, _article, _abbr, _a8, _vdv in LEVELS:
    register(_hours_to_metric(_level, _article, _a8, _vdv))


def _axis_metric(axis: str, key: str, unit: str, what: str) -> Metric:
    def compute(result, settings) -> float:
        v = result.seat_axes.get(axis)
        return math.nan if v is None else v[key]

    return Metric(
        f"seat_{axis}_{key}",
        unit,
        f"Wd weighted {what} of the seat's {axis} axis (before k = 1.4)",
        "pair",
        compute,
        json_key=f"exposure.axes.{axis}.{key}",
        label=f"{key} seat {axis}",
        fmt=".4f",
    )


def _value_metric(spec: SettingSpec) -> Metric:
    return Metric(
        spec.name,
        spec.unit,
        f"the {spec.description} compared with",
        "pair",
        lambda result, settings: float(settings[spec.name]),
        json_key=f"exposure.{spec.name}",
        fmt=".4g",
    )


for _spec in VALUES:
    register(_value_metric(_spec))
for _axis in ex.HORIZONTAL:
    register(_axis_metric(_axis, "aw", "m/s^2", "r.m.s. a_w"))
    register(_axis_metric(_axis, "vdv", "m/s^1.75", "VDV"))
