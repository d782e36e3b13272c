"""The analyzer node's own settings beside the analysis settings: topics, message type,
axis, QoS depth, rates and periods (no ROS).
"""

from __future__ import annotations

from seat_common.settings import SettingSpec, check_setting, spec_table

MESSAGE_TYPE_NAMES = ("imu", "accel_stamped")  # sensor_msgs/Imu, geometry_msgs/AccelStamped

NODE_SETTINGS: dict[str, SettingSpec] = spec_table(
    SettingSpec(
        "floor_topic",
        "floor/imu",
        "-",
        "floor (input) acceleration topic; relative names resolve in the node namespace",
    ),
    SettingSpec(
        "seat_topic", "cushion/imu", "-", "seat-surface (cushion, output) acceleration topic"
    ),
    SettingSpec(
        "message_type",
        "imu",
        "-",
        "type of both acceleration topics: imu "
        "(sensor_msgs/Imu linear_acceleration) or accel_stamped "
        "(geometry_msgs/AccelStamped accel.linear)",
        choices=MESSAGE_TYPE_NAMES,
    ),
    SettingSpec(
        "axis",
        "z",
        "-",
        "acceleration axis analysed (REP 145: z is vertical, gravity is removed by the analysis)",
        choices=("x", "y", "z"),
    ),
    SettingSpec(
        "excitation_topic",
        "excitation/frequency",
        "-",
        "std_msgs/Float64 "
        "instantaneous excitation frequency, a hint for method auto "
        "(empty = not subscribed)",
    ),
    SettingSpec(
        "qos_depth",
        5000,
        "-",
        "keep-last depth of the sensor-data input subscriptions (must hold a publisher's batch)",
        10,
        100000,
    ),
    SettingSpec(
        "update_rate_hz",
        2.0,
        "Hz",
        "rate of the published results (an update "
        "is also published as soon as a new Welch segment completes)",
        0.1,
        50.0,
    ),
    SettingSpec(
        "process_rate_hz",
        50.0,
        "Hz",
        "rate at which received samples are "
        "folded into the averages; sets the latency of the update after a "
        "completed segment",
        1.0,
        200.0,
    ),
    SettingSpec(
        "stale_timeout_s",
        2.0,
        "s",
        "diagnostics turn STALE when a stream delivers nothing new for this long (node clock)",
        0.1,
        3600.0,
    ),
    SettingSpec(
        "idle_flush_s",
        1.0,
        "s",
        "when both inputs deliver nothing new for "
        "this long (steady wall time), the result is published once more with the "
        "samples still held back for alignment, so it covers the whole record as "
        "analyze_bag's does (0 = never)",
        0.0,
        3600.0,
    ),
    SettingSpec(
        "publish_diagnostics", True, "-", "publish the status and every metric on /diagnostics"
    ),
    SettingSpec("diagnostics_period_s", 1.0, "s", "period of the /diagnostics status", 0.1, 60.0),
    SettingSpec(
        "baseline",
        "",
        "-",
        "the healthy seat (an analyze_bag JSON or a calibrated seat YAML): condition "
        "monitoring on the condition topic and /diagnostics (empty = off)",
    ),
    SettingSpec(
        "condition_period_s",
        60.0,
        "s",
        "period of the condition assessment with identification of K1 and C1 (steady time)",
        5.0,
        86400.0,
    ),
    SettingSpec(
        "condition_window_s",
        120.0,
        "s",
        "newest aligned record kept for the identification",
        10.0,
        3600.0,
    ),
)


def check_node_settings(values: dict) -> None:
    """ValueError with a one-line reason unless the node settings are valid together."""
    for name in NODE_SETTINGS:
        check_setting(name, values[name], NODE_SETTINGS)
    if values["floor_topic"] == values["seat_topic"]:
        raise ValueError(f"floor_topic and seat_topic must differ (both {values['floor_topic']!r})")
    for name in ("floor_topic", "seat_topic"):
        if not values[name]:
            raise ValueError(f"{name} must not be empty")
