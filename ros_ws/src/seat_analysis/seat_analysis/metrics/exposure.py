"""Daily exposure (ISO 2631-1 Annex B, Directive 2002/44/EC): A(8), the daily VDV, the action
and limit values and the exposure time that reaches them, at the analyze_bag JSON's
``exposure`` object. The axes: the analysed seat stream as z (Wk, k = 1) and, with
``exposure_axes = xyz``, the seat's x and y (Wd, k = 1.4); the highest axis counts.
"""

from __future__ import annotations

import math

from seat_common.settings import SettingSpec

from .. import exposure as ex
from .registry import Metric, metric, register

DAILY_EXPOSURE_H = SettingSpec(
    "daily_exposure_h",
    8.0,
    "h",
    "daily exposure duration T of A(8) and the daily VDV (Directive 2002/44/EC)",
    0.01,
    24.0,
)
A8_ACTION = SettingSpec(
    "a8_action_mps2", ex.A8_ACTION_MPS2, "m/s^2", "A(8) exposure action value", 0.01, 10.0
)
A8_LIMIT = SettingSpec(
    "a8_limit_mps2", ex.A8_LIMIT_MPS2, "m/s^2", "A(8) exposure limit value", 0.01, 10.0
)
VDV_ACTION = SettingSpec(
    "vdv_action_mps175",
    ex.VDV_ACTION_MPS175,
    "m/s^1.75",
    "daily VDV exposure action value",
    0.1,
    200.0,
)
VDV_LIMIT = SettingSpec(
    "vdv_limit_mps175",
    ex.VDV_LIMIT_MPS175,
    "m/s^1.75",
    "daily VDV exposure limit value",
    0.1,
    200.0,
)
VALUES = (A8_ACTION, A8_LIMIT, VDV_ACTION, VDV_LIMIT)


@metric(
    "daily_exposure_h",
    "h",
    "daily exposure duration T the exposure values are computed for",
    "pair",
    json_key="exposure.daily_exposure_h",
    label="exposure T",
    fmt=".4g",
    settings=(DAILY_EXPOSURE_H,),
)
def daily_exposure_h(result, settings) -> float:
    return float(settings["daily_exposure_h"])


@metric(
    "a8",
    "m/s^2",
    "daily exposure A(8) = k a_w sqrt(T / 8 h), highest axis (ISO 2631-1 Annex B.2)",
    "pair",
    json_key="exposure.a8_mps2",
    label="A(8)",
    fmt=".4f",
)
def a8(result, settings) -> float:
    top = ex.dominant(result, "aw")
    return math.nan if top is None else ex.a8(top[1]["aw"], settings["daily_exposure_h"])


@metric(
    "a8_axis",
    "-",
    "the axis giving A(8) (z, x or y; n/a without a weighted axis)",
    "pair",
    json_key="exposure.a8_axis",
    label="A(8) axis",
)
def a8_axis(result, settings) -> str | None:
    top = ex.dominant(result, "aw")
    return None if top is None else top[0]


@metric(
    "vdv_measured",
    "m/s^1.75",
    "k VDV of the measured record, highest axis (ISO 2631-1 Eq. 8)",
    "pair",
    json_key="exposure.vdv_measured_mps175",
    label="VDV measured",
    fmt=".3f",
)
def vdv_measured(result, settings) -> float:
    top = ex.dominant(result, "vdv")
    return math.nan if top is None else top[1]["vdv"]


@metric(
    "measured_exposure_s",
    "s",
    "duration of the weighted record the exposure is measured over",
    "pair",
    json_key="exposure.measured_s",
    label="measured",
    fmt=".6g",
)
def measured_exposure_s(result, settings) -> float:
    top = ex.dominant(result, "vdv")
    return math.nan if top is None else top[1]["measured_s"]


@metric(
    "vdv_day",
    "m/s^1.75",
    "daily VDV = VDV_meas (T / T_meas)^(1/4), highest axis (ISO 2631-1 Annex B.3)",
    "pair",
    json_key="exposure.vdv_mps175",
    label="VDV daily",
    fmt=".3f",
)
def vdv_day(result, settings) -> float:
    top = ex.dominant(result, "vdv")
    if top is None:
        return math.nan
    v = top[1]
    return ex.vdv_day(v["vdv"], v["measured_s"], settings["daily_exposure_h"])


def _exceeded(result, settings, a8_value: str, vdv_value: str) -> bool | None:
    a, v = result.a8, result.vdv_day
    if not (math.isfinite(a) and math.isfinite(v)):
        return None
    return bool(a >= settings[a8_value] or v >= settings[vdv_value])


@metric(
    "eav_exceeded",
    "-",
    "A(8) or the daily VDV at or above its exposure action value",
    "pair",
    json_key="exposure.eav_exceeded",
    label="EAV exceeded",
    settings=(A8_ACTION, VDV_ACTION),
)
def eav_exceeded(result, settings) -> bool | None:
    return _exceeded(result, settings, "a8_action_mps2", "vdv_action_mps175")


@metric(
    "elv_exceeded",
    "-",
    "A(8) or the daily VDV at or above its exposure limit value",
    "pair",
    json_key="exposure.elv_exceeded",
    label="ELV exceeded",
    settings=(A8_LIMIT, VDV_LIMIT),
)
def elv_exceeded(result, settings) -> bool | None:
    return _exceeded(result, settings, "a8_limit_mps2", "vdv_limit_mps175")


@metric(
    "exposure_status",
    "-",
    "OK below the action values, WARN at an action value, ERROR at a limit value",
    "pair",
    json_key="exposure.status",
    label="exposure",
)
def exposure_status(result, settings) -> str | None:
    if result.elv_exceeded is None:
        return None
    return "ERROR" if result.elv_exceeded else "WARN" if result.eav_exceeded else "OK"


def _hours_to(result, settings, a8_value: str, vdv_value: str) -> float:
    """The shorter daily exposure reaching either value at the current level [h]."""
    axes = ex.axis_values(result)
    if not axes:
        return math.nan
    times = [ex.hours_to_a8(v["aw"], settings[a8_value]) for v in axes.values()]
    times += [
        ex.hours_to_vdv(v["vdv"], v["measured_s"], settings[vdv_value]) for v in axes.values()
    ]
    return min(times)


@metric(
    "time_to_action_h",
    "h",
    "daily exposure time at the current level that reaches an action value (A(8) or VDV)",
    "pair",
    json_key="exposure.time_to_action_h",
    label="to action",
    fmt=".4g",
)
def time_to_action_h(result, settings) -> float:
    return _hours_to(result, settings, "a8_action_mps2", "vdv_action_mps175")


@metric(
    "time_to_limit_h",
    "h",
    "daily exposure time at the current level that reaches a limit value (A(8) or VDV)",
    "pair",
    json_key="exposure.time_to_limit_h",
    label="to limit",
    fmt=".4g",
)
def time_to_limit_h(result, settings) -> float:
    return _hours_to(result, settings, "a8_limit_mps2", "vdv_limit_mps175")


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
