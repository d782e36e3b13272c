"""The analyzer node's own settings beside the analysis settings: topics, message type,
axis, QoS depth, rates and periods (node_settings.yaml; no ROS).
"""

from __future__ import annotations

from seat_common.settings import SettingSpec, check_setting, load_specs

NODE_SETTINGS: dict[str, SettingSpec] = load_specs("seat_analysis", "node_settings.yaml")


def check_node_settings(values: dict) -> None:
    """ValueError with a one-line reason unless the node settings are valid together."""
    for name in NODE_SETTINGS:
        check_setting(name, values[name], NODE_SETTINGS)
    if values["floor_topic"] == values["seat_topic"]:
        raise ValueError(f"floor_topic and seat_topic must differ (both {values['floor_topic']!r})")
    for name in ("floor_topic", "seat_topic"):
        if not values[name]:
            raise ValueError(f"{name} must not be empty")
