"""Ingest two accelerometer streams (floor = input, seat = output) into aligned uniform blocks.

Pure numpy/scipy (no rclpy): the live analyzer feeds samples from its callbacks, analyze_bag
whole arrays, and both get the same numbers. Modules: rate (detection), stream (intake and
resampling of one stream), interpolation, segments (DC removal, blocks), aligner
(StreamAligner). Methods and guarantees: docs/analysis.md, Ingestion.
"""

from __future__ import annotations

from .aligner import STREAMS, StreamAligner, align_records
from .rate import ROUND_RATES_HZ, estimate_rate, snap_rate
from .segments import AlignedBlock

__all__ = [
    "ROUND_RATES_HZ",
    "STREAMS",
    "AlignedBlock",
    "StreamAligner",
    "align_records",
    "estimate_rate",
    "flat_counters",
    "snap_rate",
]


def flat_counters(counters: dict) -> dict:
    """One level of keys (``received_floor``, ...) for diagnostics KeyValue lists."""
    out = {}
    for key, val in counters.items():
        if isinstance(val, dict):
            for sub, x in val.items():
                out[f"{key}_{sub}"] = x
        else:
            out[key] = val
    return out
