"""Names the suite's packages share: the namespace, the simulator's and the analyzer's topics
(INTERFACES.md, relative to the namespace), the joint names and standard gravity.
"""

from __future__ import annotations

DEFAULT_NAMESPACE = "/seat"

# simulator
FLOOR_TOPIC = "floor/imu"
CUSHION_TOPIC = "cushion/imu"
JOINTS_TOPIC = "joint_states"
FREQUENCY_TOPIC = "excitation/frequency"
SIMULATOR_TOPICS = (FLOOR_TOPIC, CUSHION_TOPIC, JOINTS_TOPIC, FREQUENCY_TOPIC)
JOINT_NAMES = ("suspension", "cushion")

# analyzer
TRANSMISSIBILITY_TOPIC = "transmissibility"
PEAK_TOPIC = "transmissibility/peak"
RESONANCE_TOPIC = "transmissibility/resonance_frequency"
SEAT_VALUE_TOPIC = "seat_value"
ANALYZER_TOPICS = (TRANSMISSIBILITY_TOPIC, PEAK_TOPIC, RESONANCE_TOPIC, SEAT_VALUE_TOPIC)
# analyzer: daily exposure (std_msgs/Float64) and seat condition (std_msgs/String, JSON)
EXPOSURE_A8_TOPIC = "exposure/a8"
EXPOSURE_VDV_TOPIC = "exposure/vdv"
EXPOSURE_TIME_TO_ACTION_TOPIC = "exposure/time_to_action"
EXPOSURE_TIME_TO_LIMIT_TOPIC = "exposure/time_to_limit"
EXPOSURE_TOPICS = (
    EXPOSURE_A8_TOPIC,
    EXPOSURE_VDV_TOPIC,
    EXPOSURE_TIME_TO_ACTION_TOPIC,
    EXPOSURE_TIME_TO_LIMIT_TOPIC,
)
CONDITION_TOPIC = "condition"

DIAGNOSTICS_TOPIC = "/diagnostics"
STANDARD_GRAVITY = 9.80665  # m/s^2; a REP 145 IMU at rest reports +g on z


def absolute(name: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """A topic relative to the namespace as an absolute name ('floor/imu' -> '/seat/floor/imu')."""
    ns = namespace.strip("/")
    return f"/{ns}/{name}" if ns else f"/{name}"
