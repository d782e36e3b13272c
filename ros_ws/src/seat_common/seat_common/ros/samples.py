"""Acceleration samples of a raw (serialized) subscription: the bag reader's CDR decoders
(`seat_common.bag.records`), rclpy's deserialiser for anything else. A raw take builds no
Python message (an Imu: header, three vectors, three covariance arrays) for each of the
thousands of samples a second.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from geometry_msgs.msg import AccelStamped
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

from ..bag import records
from ..bag.records import Fallback

# message_type parameter -> (message class, its type name)
ACCEL_TYPES = {"imu": (Imu, records.IMU), "accel_stamped": (AccelStamped, records.ACCEL_STAMPED)}

# A publisher without rclpy's default event handlers (incompatible QoS / type warnings): each
# is one more entity in every wait of the executor, and the subscriber's side reports the
# same mismatch. For the publishers of a node that takes samples at a high rate.
NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)


def _deserialized(raw: bytes, cls) -> Any:
    """The message, or None when the bytes are none of this type (a NaN sample results,
    which the analysis rejects and counts).
    """
    try:
        return deserialize_message(raw, cls)
    except RuntimeError:  # rclpy's RMWError
        return None


def axis_decoder(message_type: str, axis: str) -> Callable[[bytes], tuple[float, float]]:
    """raw CDR -> (header stamp [s], acceleration along `axis` [m/s^2])."""
    cls, msgtype = ACCEL_TYPES[message_type]

    def decode(raw: bytes) -> tuple[float, float]:
        try:
            sec, nanosec, value = records.stamped_vector(raw, msgtype, axis)
        except Fallback:
            msg = _deserialized(raw, cls)
            if msg is None:
                return math.nan, math.nan
            sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
            value = getattr(records.acceleration_vector(msg, msgtype), axis)
        return sec + nanosec * 1e-9, value

    return decode


def xyz_decoder(message_type: str) -> Callable[[bytes], tuple[float, tuple[float, ...]]]:
    """raw CDR -> (header stamp [s], (x, y, z) acceleration [m/s^2])."""
    cls, msgtype = ACCEL_TYPES[message_type]

    def decode(raw: bytes) -> tuple[float, tuple[float, ...]]:
        try:
            sec, nanosec, xyz = records.stamped_xyz(raw, msgtype)
        except Fallback:
            msg = _deserialized(raw, cls)
            if msg is None:
                return math.nan, (math.nan,) * 3
            sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
            vec = records.acceleration_vector(msg, msgtype)
            xyz = (vec.x, vec.y, vec.z)
        return sec + nanosec * 1e-9, xyz

    return decode
