"""rosbag2 bags without ROS: MCAP through the ``mcap`` library, sqlite3 through rosbags.

Modules, one purpose each (as rosbags lays out its own): ``qos`` (the one QoS model),
``records`` (CDR records of the fixed-layout messages), ``metadata`` (metadata.yaml),
``storage_mcap`` / ``storage_sqlite3`` (one storage file), ``chunks`` (where a chunk's
messages are, for bulk decoding), ``storage`` + ``reader`` (reading), ``writer`` and
``split_writer`` (writing, rosbag2-style splitting), ``compression`` (rosbag2's zstd
message/file compression), ``recovery`` (reindex), ``convert`` (copy_bag). docs/bags.md
says how they work together. Nothing here imports rclpy.
"""

from ..topics import STANDARD_GRAVITY
from .convert import copy_bag
from .errors import BagError
from .metadata import METADATA_VERSION, ROS_DISTRO, bag_message_counts, read_metadata
from .qos import (
    INFINITE,
    INFINITE_NS,
    QOS_PRESETS,
    QosSpec,
    duration_pair,
    offered_qos_yaml,
    pair_ns,
    parse_offered_qos,
    playback_qos,
    qos_compatible,
    qos_profile_yaml,
    reliable_qos,
    sensor_data_qos,
    subscription_qos,
    transient_local_qos,
)
from .reader import (
    AccelSeries,
    BagReader,
    iter_messages,
    list_topics,
    open_bag,
    read_acceleration,
    read_float64,
    read_series,
)
from .records import (
    ACCEL_MSGTYPES,
    ACCEL_STAMPED,
    FLOAT64,
    IMU,
    JOINT_STATE,
    float64_records,
    imu_records,
    joint_state_records,
    message_definition,
)
from .recovery import ReindexResult, reindex
from .split_writer import MIN_SPLIT_BYTES, RecordingBag, SplitPolicy
from .writer import BagWriter, remove_bag

__all__ = [
    "ACCEL_MSGTYPES",
    "ACCEL_STAMPED",
    "FLOAT64",
    "IMU",
    "INFINITE",
    "INFINITE_NS",
    "JOINT_STATE",
    "METADATA_VERSION",
    "MIN_SPLIT_BYTES",
    "QOS_PRESETS",
    "ROS_DISTRO",
    "STANDARD_GRAVITY",
    "AccelSeries",
    "BagError",
    "BagReader",
    "BagWriter",
    "QosSpec",
    "RecordingBag",
    "ReindexResult",
    "SplitPolicy",
    "bag_message_counts",
    "copy_bag",
    "duration_pair",
    "float64_records",
    "imu_records",
    "iter_messages",
    "joint_state_records",
    "list_topics",
    "message_definition",
    "offered_qos_yaml",
    "open_bag",
    "pair_ns",
    "parse_offered_qos",
    "playback_qos",
    "qos_compatible",
    "qos_profile_yaml",
    "read_acceleration",
    "read_float64",
    "read_metadata",
    "read_series",
    "reindex",
    "reliable_qos",
    "remove_bag",
    "sensor_data_qos",
    "subscription_qos",
    "transient_local_qos",
]
