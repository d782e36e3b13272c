"""seat_common.ros.samples: the live analyzer's decoders of raw Imu / AccelStamped samples
equal rclpy's own deserialisation, on the CDR fast path and on the fallback.
"""

import math

import pytest
from geometry_msgs.msg import AccelStamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from seat_common.bag import records
from seat_common.ros import samples

pytestmark = pytest.mark.unit


def _messages(message_type):
    for k in range(9):  # frame ids of every padding length
        msg = Imu() if message_type == "imu" else AccelStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000 + k, 123_456_789 - k
        msg.header.frame_id = "f" * k
        vec = records.acceleration_vector(msg, samples.ACCEL_TYPES[message_type][1])
        vec.x, vec.y, vec.z = 0.5 + k, -1.25 * k, 9.80665 + k / 7
        if message_type == "imu":
            msg.angular_velocity.z = 3.0  # a neighbour that must not be read
        yield msg, vec


def _check(message_type):
    for msg, vec in _messages(message_type):
        raw = serialize_message(msg)
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        for axis in "xyz":
            assert samples.axis_decoder(message_type, axis)(raw) == (stamp, getattr(vec, axis))
        assert samples.xyz_decoder(message_type)(raw) == (stamp, (vec.x, vec.y, vec.z))


@pytest.mark.parametrize("message_type", ["imu", "accel_stamped"])
def test_decoders_equal_the_message_fields(message_type):
    _check(message_type)


@pytest.mark.parametrize("message_type", ["imu", "accel_stamped"])
def test_decoders_fall_back_to_rclpy_deserialisation(message_type, monkeypatch):
    def refuse(*args):
        raise records.Fallback

    monkeypatch.setattr(records, "stamped_vector", refuse)
    monkeypatch.setattr(records, "stamped_xyz", refuse)
    _check(message_type)


def test_a_truncated_message_is_a_nan_sample_not_a_value():
    """NaN: the analysis rejects the sample and counts it (a raise would end the node)."""
    raw = serialize_message(next(_messages("imu"))[0])[:-8]
    with pytest.raises(records.Fallback):
        records.stamped_xyz(raw, records.IMU)
    stamp, value = samples.axis_decoder("imu", "z")(raw)
    assert math.isnan(stamp) and math.isnan(value)
    stamp, xyz = samples.xyz_decoder("imu")(raw)
    assert math.isnan(stamp) and all(math.isnan(v) for v in xyz)
