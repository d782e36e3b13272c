"""CDR records of the suite's fixed-layout messages (Imu, AccelStamped, Float64, JointState):
builders for the writers and decoders for the readers, numpy over the fixed layout.

Little-endian plain CDR (encapsulation ``00 01 00 00``); alignment is relative to the byte
after the 4-byte encapsulation header. Every builder is bit-identical to rosbags'
``serialize_cdr`` (tests/test_bag_io.py); every decoder falls back to the full
deserialiser (the caller's) for anything that is not plain CDR of the expected size.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from ..topics import STANDARD_GRAVITY

IMU = "sensor_msgs/msg/Imu"
ACCEL_STAMPED = "geometry_msgs/msg/AccelStamped"
FLOAT64 = "std_msgs/msg/Float64"
JOINT_STATE = "sensor_msgs/msg/JointState"
ACCEL_MSGTYPES = (IMU, ACCEL_STAMPED)

NS = 1_000_000_000
MAX_STAMP_NS = (2**31) * NS  # builtin_interfaces/Time.sec is int32
AXIS_OFFSET = {"x": 0, "y": 8, "z": 16}
# After std_msgs/Header (8-aligned): where the wanted Vector3 starts and how many bytes
# follow the header. Imu: orientation(32) + covariance(72) + angular_velocity(24) +
# covariance(72), then linear_acceleration(24) + covariance(72). AccelStamped: accel.linear
# (24) + accel.angular(24).
LAYOUT = {IMU: (200, 296), ACCEL_STAMPED: (0, 48)}
_BLOCK = 4096  # records built per numpy pass
_CDR_LE = b"\x00\x01\x00\x00"


@lru_cache(maxsize=1)
def typestore() -> Any:
    """rosbags' ROS 2 Jazzy typestore (definitions, hashes, full (de)serialisation)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def message_definition(msgtype: str) -> tuple[str, str]:
    """(ros2msg definition with its dependencies, RIHS01 hash) from the Jazzy typestore."""
    from .errors import BagError

    store = typestore()
    if msgtype not in store.types:
        raise BagError(f"unknown message type '{msgtype}' (not in the ROS 2 Jazzy typestore)")
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return msgdef, store.hash_rihs01(msgtype)


# --------------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------------
def check_stamps(stamps_ns: Any) -> np.ndarray:
    arr = np.asarray(stamps_ns)
    if arr.ndim != 1:
        raise ValueError(f"stamps_ns must be one-dimensional, got shape {arr.shape}")
    if arr.size and arr.dtype.kind not in "iu":
        raise ValueError(f"stamps_ns must be integer nanoseconds, got dtype {arr.dtype}")
    stamps = arr.astype(np.int64, copy=False)
    if stamps.size:
        if np.any(np.diff(stamps) < 0):
            raise ValueError("stamps_ns must be non-decreasing")
        if stamps[0] < 0 or stamps[-1] >= MAX_STAMP_NS:
            raise ValueError("stamps_ns must lie in [0, 2**31 s)")
    return stamps


def check_values(values: Any, n: int, name: str, width: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    shape = (n,) if width is None else (n, width)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


# --------------------------------------------------------------------------------------------
# builders
# --------------------------------------------------------------------------------------------
def _header(frame_id: str) -> bytes:
    """CDR of std_msgs/Header with a zero stamp (unpadded, relative to the payload)."""
    if not isinstance(frame_id, str):
        raise ValueError("frame_id must be a string")
    name = frame_id.encode("utf-8") + b"\x00"
    return struct.pack("<iiI", 0, 0, len(name)) + name


def _pad(out: bytes | bytearray, k: int) -> bytes:
    return bytes(-len(out) % k)


def _stamp_fields(rows: np.ndarray, stamps: np.ndarray) -> None:
    sec, nsec = np.divmod(stamps, NS)
    rows[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
    rows[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(-1, 4)


def _doubles(rows: np.ndarray, at: int, values: np.ndarray) -> None:
    k = values.shape[1] if values.ndim == 2 else 1
    data = np.ascontiguousarray(values, dtype="<f8").view(np.uint8).reshape(len(rows), 8 * k)
    rows[:, at : at + 8 * k] = data


def _blocks(template: bytes, stamps: np.ndarray, fill) -> Iterator[tuple[int, bytes]]:
    """(stamp, record) for every stamp: ``template`` copied, stamped, and ``fill(rows, i)``
    patched in for the block starting at sample i.
    """
    base = np.frombuffer(template, np.uint8)
    for i in range(0, stamps.size, _BLOCK):
        block = stamps[i : i + _BLOCK]
        rows = np.tile(base, (block.size, 1))
        _stamp_fields(rows, block)
        fill(rows, i)
        for ns, row in zip(block.tolist(), rows, strict=True):
            yield ns, row.tobytes()


def imu_records(
    stamps_ns: Any,
    accel_z_mps2: Any,
    frame_id: str,
    accel_xy: Any = None,
    *,
    add_gravity: bool = True,
    accel_noise_variance: float = 0.0,
) -> Iterator[tuple[int, bytes]]:
    """Serialised sensor_msgs/msg/Imu records (REP 145) for BagWriter.write_records.

    ``header.stamp`` is the sample time exactly and the record time equals it.
    ``add_gravity`` adds +STANDARD_GRAVITY to z (a sensor at rest reports +g). Orientation is
    unknown (``orientation_covariance[0] = -1``), angular velocity zero with zero covariance,
    ``linear_acceleration_covariance`` is ``accel_noise_variance`` on the diagonal. Arguments
    are validated eagerly; records are built lazily, a block at a time.
    """
    stamps = check_stamps(stamps_ns)
    n = stamps.size
    z = check_values(accel_z_mps2, n, "accel_z_mps2")
    if add_gravity:
        z = z + STANDARD_GRAVITY
    xy = np.zeros((n, 2)) if accel_xy is None else check_values(accel_xy, n, "accel_xy", 2)
    variance = float(accel_noise_variance)
    if not (math.isfinite(variance) and variance >= 0.0):
        raise ValueError(
            f"accel_noise_variance must be finite and >= 0, got {accel_noise_variance}"
        )
    head = _header(frame_id)
    head += _pad(head, 8)
    end = len(head)
    body = np.zeros(37)  # orientation(4), covariance(9), angular(3+9), linear(3), covariance
    body[3] = 1.0  # orientation.w
    body[4] = -1.0  # orientation_covariance[0]: orientation unknown
    body[28:37] = np.diag([variance] * 3).ravel()
    template = _CDR_LE + head + body.astype("<f8").tobytes()
    accel = np.column_stack([xy, z])
    at = 4 + end + LAYOUT[IMU][0]
    return _blocks(template, stamps, lambda rows, i: _doubles(rows, at, accel[i : i + len(rows)]))


def float64_records(stamps_ns: Any, values: Any) -> Iterator[tuple[int, bytes]]:
    """Serialised std_msgs/msg/Float64 records (no header: the record time is the stamp)."""
    stamps = check_stamps(stamps_ns)
    vals = check_values(values, stamps.size, "values").astype("<f8")
    return ((ns, _CDR_LE + v.tobytes()) for ns, v in zip(stamps.tolist(), vals, strict=True))


def joint_state_records(
    stamps_ns: Any,
    names: Sequence[str],
    position: Any = None,
    velocity: Any = None,
    effort: Any = None,
    frame_id: str = "",
) -> Iterator[tuple[int, bytes]]:
    """Serialised sensor_msgs/msg/JointState records; arrays shaped (n, len(names)) or None
    (an empty sequence).
    """
    stamps = check_stamps(stamps_ns)
    names = [str(x) for x in names]
    n, k = stamps.size, len(names)
    cols = [
        None if arr is None else check_values(arr, n, label, k)
        for label, arr in (("position", position), ("velocity", velocity), ("effort", effort))
    ]
    out = bytearray(_header(frame_id))
    out += _pad(out, 4) + struct.pack("<I", k)
    for name in names:  # sequence<string>: each 4-aligned, length with the NUL
        data = name.encode("utf-8") + b"\x00"
        out += _pad(out, 4) + struct.pack("<I", len(data)) + data
    offsets = []
    for col in cols:  # sequence<float64>: 4-aligned count, 8-aligned elements if any
        out += _pad(out, 4) + struct.pack("<I", 0 if col is None else k)
        if col is not None and k:
            out += _pad(out, 8)
            offsets.append(4 + len(out))
            out += bytes(8 * k)
        else:
            offsets.append(None)
    template = _CDR_LE + bytes(out)

    def fill(rows: np.ndarray, i: int) -> None:
        for col, at in zip(cols, offsets, strict=True):
            if at is not None:
                _doubles(rows, at, col[i : i + len(rows)])

    return _blocks(template, stamps, fill)


# --------------------------------------------------------------------------------------------
# decoders: one message
# --------------------------------------------------------------------------------------------
class Fallback(Exception):
    """Not plain CDR of the expected layout: use the full deserialiser."""


def _vector_at(raw: bytes | memoryview, msgtype: str) -> tuple[str, int, int, int]:
    """(byte order, sec, nanosec, offset of the acceleration Vector3) of an Imu
    (linear_acceleration) or AccelStamped (accel.linear) message's CDR; Fallback for anything
    but plain CDR (little or big endian) of exactly the expected size.
    """
    before, after = LAYOUT[msgtype]
    if len(raw) < 16 or raw[0] != 0 or raw[1] > 1:
        raise Fallback
    order = "<" if raw[1] else ">"
    sec, nanosec, slen = struct.unpack_from(order + "iII", raw, 4)
    header_end = (12 + slen + 7) & ~7
    if not 0 <= len(raw) - 4 - header_end - after < 4:
        raise Fallback
    return order, sec, nanosec, 4 + header_end + before


def stamped_vector(raw: bytes | memoryview, msgtype: str, axis: str) -> tuple[int, int, float]:
    """(sec, nanosec, value of one axis) straight from the CDR; Fallback (see _vector_at)."""
    order, sec, nanosec, at = _vector_at(raw, msgtype)
    (value,) = struct.unpack_from(order + "d", raw, at + AXIS_OFFSET[axis])
    return sec, nanosec, value


def stamped_xyz(raw: bytes | memoryview, msgtype: str) -> tuple[int, int, tuple[float, ...]]:
    """(sec, nanosec, (x, y, z)) straight from the CDR; Fallback (see _vector_at)."""
    order, sec, nanosec, at = _vector_at(raw, msgtype)
    return sec, nanosec, struct.unpack_from(order + "3d", raw, at)


def acceleration_vector(msg: Any, msgtype: str) -> Any:
    """The acceleration Vector3 of a deserialised Imu or AccelStamped message."""
    return msg.linear_acceleration if msgtype == IMU else msg.accel.linear


def float64_value(raw: bytes | memoryview) -> float:
    """std_msgs/Float64.data of plain CDR; Fallback otherwise."""
    if len(raw) < 12 or raw[0] != 0 or raw[1] > 1:
        raise Fallback
    return struct.unpack_from("<d" if raw[1] else ">d", raw, 4)[0]


def frame_id(raw: bytes | memoryview) -> str:
    """header.frame_id of a message whose first field is a std_msgs/Header (plain CDR);
    Fallback when the bytes are not what the deserialiser would accept.
    """
    if len(raw) < 16 or raw[0] != 0 or raw[1] > 1:
        raise Fallback
    (slen,) = struct.unpack_from("<I" if raw[1] else ">I", raw, 12)
    if slen < 1 or 16 + slen > len(raw):
        raise Fallback
    try:
        return bytes(raw[16 : 16 + slen - 1]).decode("utf-8")
    except UnicodeDecodeError:
        raise Fallback from None


# --------------------------------------------------------------------------------------------
# decoders: many messages of one chunk at once
# --------------------------------------------------------------------------------------------
CDR_HEAD = np.dtype(  # plain CDR of a message whose first field is a std_msgs/Header
    [
        ("encapsulation", "<u2"),  # bytes 00 01: plain CDR, little endian
        ("options", "<u2"),
        ("sec", "<i4"),
        ("nanosec", "<u4"),
        ("frame_id_length", "<u4"),
    ]
)
FLOAT64_CDR = np.dtype([("encapsulation", "<u2"), ("options", "<u2"), ("data", "<f8")])
_LE = 0x0100  # the encapsulation bytes 00 01 as a little-endian u2


def at(buf: Any, dtype: Any, positions: np.ndarray) -> np.ndarray:
    """The ``dtype`` item (a number or a packed record) starting at each byte position of
    ``buf`` (bytes-like or a uint8 array), unaligned: one fancy index over an overlapping
    view of the buffer, whatever the item's size. Every item must lie within ``buf``.
    """
    dt = np.dtype(dtype)
    n = max(0, memoryview(buf).nbytes - dt.itemsize + 1)
    return np.ndarray((n,), f"V{dt.itemsize}", buf, 0, (1,))[positions].view(dt)


def accel_block(
    buf: np.ndarray, start: np.ndarray, size: np.ndarray, msgtype: str, axis: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`stamped_vector` over the little-endian messages at ``start`` (byte
    offsets into ``buf``) of ``size`` bytes: (ok, sec, nanosec, value); ok False where the
    message must go through :func:`stamped_vector` or the deserialiser.
    """
    before, after = LAYOUT[msgtype]
    ok = size >= CDR_HEAD.itemsize
    head = at(buf, CDR_HEAD, start if ok.all() else np.where(ok, start, 0))
    ok &= head["encapsulation"] == _LE
    header_end = (12 + head["frame_id_length"].astype(np.int64) + 7) & ~7
    spare = size - 4 - header_end - after
    ok &= (spare >= 0) & (spare < 4)
    where = np.where(ok, start + 4 + header_end + before + AXIS_OFFSET[axis], 0)
    sec, nanosec = head["sec"].astype(np.int64), head["nanosec"].astype(np.int64)
    return ok, sec, nanosec, at(buf, "<f8", where)


def float64_block(
    buf: np.ndarray, start: np.ndarray, size: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`float64_value` for little-endian messages: (ok, value)."""
    ok = size >= FLOAT64_CDR.itemsize
    rec = at(buf, FLOAT64_CDR, start if ok.all() else np.where(ok, start, 0))
    return ok & (rec["encapsulation"] == _LE), rec["data"].copy()
