"""The fleet table: one row per bag, as a pyarrow Table and ``fleet.parquet``.

Columns (INTERFACES.md, at least): ``bag``, ``duration_s``, ``a8_mps2``, ``vdv_mps175``,
``seat_value``, ``resonance_frequency_hz``, ``peak_transmissibility``, ``status``; then
``vehicle``, ``error``, ``start_time``, ``size_bytes`` and every other value the per-bag
analysis gives (per_bag.flatten), in the order they first appear. A column is typed by its
values (bool, int64, float64, string, list<string>); a bag without a value has null.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

LEADING = (
    "bag",
    "vehicle",
    "status",
    "error",
    "start_time",
    "duration_s",
    "a8_mps2",
    "vdv_mps175",
    "seat_value",
    "resonance_frequency_hz",
    "peak_transmissibility",
    "damping_ratio",
)
INTERNAL = ("start_ns", "custom_data")  # used to build the row, not columns
STRINGS = ("bag", "vehicle", "status", "error")
FLOATS = LEADING[LEADING.index("duration_s") :]  # the leading columns measured per bag


def _column_type(name: str, values: list):
    import pyarrow as pa

    if name in STRINGS:
        return pa.string()
    if name in FLOATS:
        return pa.float64()
    present = [v for v in values if v is not None]
    if not present:
        return pa.float64()  # a value no bag has (an error-only fleet): numeric null
    if all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64()
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.float64()
    if all(isinstance(v, list) for v in present):
        return pa.list_(pa.string())
    return pa.string()


def _cast(value, kind: str):
    if value is None:
        return None
    if kind == "list":
        return [v if isinstance(v, str) else json.dumps(v) for v in value]
    if kind == "string" and not isinstance(value, str):
        return json.dumps(value)
    return value


def build_table(rows: Sequence[dict], metadata: dict | None = None):
    """pyarrow Table of the rows (dicts as made by engine.run), columns as above;
    ``metadata``: JSON-able run facts stored in the schema (``seatvib.fleet``).
    """
    import pyarrow as pa

    names = list(LEADING)
    for row in rows:
        names.extend(k for k in row if k not in names and k not in INTERNAL)
    columns = {}
    for name in names:
        if name == "start_time":
            ns = [r.get("start_ns") for r in rows]
            columns[name] = pa.array(ns, pa.timestamp("ns", tz="UTC"))
            continue
        values = [r.get(name) for r in rows]
        kind = _column_type(name, values)
        tag = "list" if pa.types.is_list(kind) else "string" if kind == pa.string() else ""
        columns[name] = pa.array([_cast(v, tag) for v in values], kind)
    meta = {"seatvib.fleet": json.dumps(metadata or {}, sort_keys=True)}
    return pa.table(columns, metadata=meta)


def write_parquet(table, path: Path) -> None:
    import pyarrow.parquet as pq

    pq.write_table(table, path)


def read_parquet(path: Path):
    import pyarrow.parquet as pq

    return pq.read_table(path)
