"""Daily exposure (ISO 2631-1 Annex B, Directive 2002/44/EC) against hand-computed cases:
sines of known a_w (Wk / Wd at that frequency), durations that cross the action and limit
values, the highest axis with k = 1.4 on x/y, and the analyze_bag JSON's `exposure` object.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from seat_analysis import analysis, exposure, weighting

pytestmark = pytest.mark.unit

FS = 100.0
T_S = 240.0


def sine_result(
    aw_z: float,
    f_hz: float = 4.0,
    aw_x: float | None = None,
    f_x_hz: float = 1.0,
    **settings,
):
    """analyze_records of a random floor and a seat sine whose Wk-weighted r.m.s. is aw_z
    (and an x sine of Wd-weighted r.m.s. aw_x, with exposure_axes xyz).
    """
    n = int(T_S * FS)
    t = np.arange(n) / FS
    rng = np.random.default_rng(1)
    floor = rng.normal(0.0, 1.0, n)
    amp = aw_z * math.sqrt(2) / float(weighting.weighting_factor("Wk", f_hz))
    seat = 9.80665 + amp * np.sin(2 * np.pi * f_hz * t)
    horizontal = None
    if aw_x is not None:
        amp_x = aw_x * math.sqrt(2) / float(weighting.weighting_factor("Wd", f_x_hz))
        horizontal = {"x": (t, amp_x * np.sin(2 * np.pi * f_x_hz * t)), "y": (t, 0.0 * t)}
        settings["exposure_axes"] = "xyz"
    return analysis.analyze_records(t, floor, t, seat, settings, seat_horizontal=horizontal)


def sine_vdv(aw: float, seconds: float) -> float:
    """VDV of a sine of r.m.s. aw over `seconds`: int (A sin)^4 dt = 3 A^4 T / 8."""
    amplitude = aw * math.sqrt(2)
    return amplitude * (3.0 * seconds / 8.0) ** 0.25


def test_formulas_by_hand():
    assert exposure.a8(0.5, 8.0) == pytest.approx(0.5)
    assert exposure.a8(1.0, 2.0) == pytest.approx(0.5)
    assert exposure.vdv_day(5.0, 3600.0, 16.0) == pytest.approx(10.0)
    assert exposure.hours_to_a8(1.0, 0.5) == pytest.approx(2.0)
    assert exposure.hours_to_vdv(9.1, 1800.0, 9.1) == pytest.approx(0.5)
    assert exposure.hours_to_a8(0.0, 0.5) == math.inf


@pytest.mark.parametrize(
    ("aw", "hours", "status"),
    [(0.6, 4.0, "OK"), (0.6, 8.0, "WARN"), (0.9, 24.0, "ERROR"), (1.3, 8.0, "ERROR")],
)
def test_sine_of_known_aw_crosses_the_values(aw, hours, status):
    res = sine_result(aw, daily_exposure_h=hours)
    assert res.seat.aw == pytest.approx(aw, rel=0.01)
    assert res.a8 == pytest.approx(aw * math.sqrt(hours / 8.0), rel=0.01)
    assert res.a8_axis == "z"
    measured = res.measured_exposure_s
    assert measured == pytest.approx(T_S, abs=3.0)
    vdv = sine_vdv(aw, measured)
    assert res.vdv_measured == pytest.approx(vdv, rel=0.02)
    assert res.vdv_day == pytest.approx(vdv * (hours * 3600 / measured) ** 0.25, rel=0.02)
    # A(8) reaches a value at 8 h (value / aw)^2, a sine's VDV at 8/3 (value / A)^4 s
    for got, a8_value, vdv_value in (
        (res.time_to_action_h, 0.5, 9.1),
        (res.time_to_limit_h, 1.15, 21.0),
    ):
        by_vdv = 8.0 / 3.0 * (vdv_value / (aw * math.sqrt(2))) ** 4 / 3600.0
        assert got == pytest.approx(min(8.0 * (a8_value / aw) ** 2, by_vdv), rel=0.02)
    assert res.exposure_status == status
    assert res.eav_exceeded is (status != "OK")
    assert res.elv_exceeded is (status == "ERROR")


def test_vdv_can_reach_its_action_value_first():
    """A crest-rich signal: VDV per hour grows faster than A(8), so with a stricter VDV
    action value the VDV criterion decides time_to_action_h.
    """
    res = sine_result(0.3, daily_exposure_h=8.0, vdv_action_mps175=2.0)
    vdv_h = res.measured_exposure_s / 3600.0 * (2.0 / res.vdv_measured) ** 4
    assert vdv_h < 8.0 * (0.5 / 0.3) ** 2
    assert res.time_to_action_h == pytest.approx(vdv_h, rel=1e-9)
    assert res.eav_exceeded is True and res.exposure_status == "WARN"


def test_horizontal_axis_with_its_factor_decides():
    """x at Wd a_w 0.5 counts 1.4 x 0.5 = 0.7 > z at 0.6: A(8) is the x axis'."""
    res = sine_result(0.6, aw_x=0.5, daily_exposure_h=8.0)
    assert res.seat_x_aw == pytest.approx(0.5, rel=0.01)
    assert res.seat_y_aw == pytest.approx(0.0, abs=1e-9)
    assert res.a8_axis == "x"
    assert res.a8 == pytest.approx(1.4 * 0.5, rel=0.01)
    # ... and below z's level it does not
    low = sine_result(0.6, aw_x=0.3, daily_exposure_h=8.0)
    assert low.a8_axis == "z" and low.a8 == pytest.approx(0.6, rel=0.01)


def test_exposure_object_in_the_json():
    res = sine_result(0.6, daily_exposure_h=8.0)
    doc = res.to_json("/f", "/s")["exposure"]
    for key in ("daily_exposure_h", "a8_mps2", "vdv_mps175", "eav_exceeded", "elv_exceeded"):
        assert key in doc
    assert doc["a8_mps2"] == pytest.approx(res.a8)
    assert doc["vdv_mps175"] == pytest.approx(res.vdv_day)
    assert doc["eav_exceeded"] is True and doc["elv_exceeded"] is False
    assert doc["status"] == "WARN" and doc["a8_action_mps2"] == 0.5
    assert doc["axes"]["x"]["aw"] is None  # not given


def test_no_exposure_without_a_wk_weighted_vertical():
    res = sine_result(0.6, weighting="Wd")
    assert math.isnan(res.a8) and res.exposure_status is None
    assert res.to_json("/f", "/s")["exposure"]["a8_mps2"] is None


@pytest.mark.parametrize(
    ("settings", "reason"),
    [
        ({"daily_exposure_h": 25.0}, "daily_exposure_h"),
        ({"daily_exposure_h": 0.0}, "daily_exposure_h"),
        ({"a8_action_mps2": 1.2}, "must be below a8_limit_mps2"),
        ({"vdv_limit_mps175": 5.0}, "must be below vdv_limit_mps175"),
        ({"exposure_axes": "xy"}, "exposure_axes"),
    ],
)
def test_bad_exposure_settings_are_refused(settings, reason):
    with pytest.raises(ValueError, match=reason):
        analysis.check_settings(settings)


@pytest.mark.parametrize(
    ("aw", "level", "words"),
    [
        (0.3, "OK", "below the action values"),
        (0.6, "WARN", "at or above the exposure action value (0.5 / 9.1)"),
        (1.3, "ERROR", "at or above the exposure limit value (1.15 / 21)"),
    ],
)
def test_the_analyzer_exposure_status(aw, level, words):
    """The node's second diagnostics status: WARN at the action value, ERROR at the limit."""
    from seat_analysis.diagnostics import exposure_status

    got, message, values = exposure_status(sine_result(aw))
    assert got == level and words in message, message
    assert values["a8"] == pytest.approx(aw, rel=0.01) and values["a8_axis"] == "z"
    assert exposure_status(analysis.AnalysisResult())[0] == "OK"  # before any data


@pytest.mark.ros
def test_analyze_bag_reads_the_seat_x_and_y_with_exposure_axes_xyz(tmp_path):
    """A bag whose seat y carries the larger (k-weighted) vibration: A(8) is y's."""
    import json

    from seat_analysis import cli_analyze_bag
    from seat_common.bag import BagWriter

    n = int(T_S * FS)
    t = np.arange(n) / FS
    stamps = 1_700_000_000 * 10**9 + np.arange(n, dtype=np.int64) * 10**7
    floor = np.random.default_rng(2).normal(0.0, 1.0, n)
    z = 0.4 * math.sqrt(2) / float(weighting.weighting_factor("Wk", 4.0))
    y = 0.5 * math.sqrt(2) / float(weighting.weighting_factor("Wd", 1.0))
    seat_xy = np.column_stack([0.0 * t, y * np.sin(2 * np.pi * t)])
    with BagWriter(tmp_path / "bag") as bag:
        bag.write_imu_series("/seat/floor/imu", stamps, floor, "floor")
        bag.write_imu_series(
            "/seat/cushion/imu", stamps, z * np.sin(8 * np.pi * t), "seat", seat_xy
        )
    out = tmp_path / "a.json"
    args = [str(tmp_path / "bag"), "--json", str(out), "--quiet", "-p", "exposure_axes=xyz"]
    assert cli_analyze_bag.main(args) == 0
    doc = json.loads(out.read_text())["exposure"]
    assert doc["a8_axis"] == "y"
    assert doc["a8_mps2"] == pytest.approx(1.4 * 0.5, rel=0.01)
    assert doc["axes"]["y"]["aw"] == pytest.approx(0.5, rel=0.01)
    assert doc["axes"]["x"]["aw"] == pytest.approx(0.0, abs=1e-9)
    # the default reads z only
    assert cli_analyze_bag.main(args[:-2]) == 0
    doc = json.loads(out.read_text())["exposure"]
    assert doc["a8_axis"] == "z" and doc["a8_mps2"] == pytest.approx(0.4, rel=0.01)
    refused = tmp_path / "b.json"
    bad = [str(tmp_path / "bag"), "--json", str(refused), "-p", "exposure_axes=xyz"]
    assert cli_analyze_bag.main([*bad, "--axis", "x"]) == 1
    assert not refused.exists()
