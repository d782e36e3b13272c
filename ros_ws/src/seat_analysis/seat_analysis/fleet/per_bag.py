"""One bag of a fleet: analyze_bag's own analysis (cli_analyze_bag read_bag -> analyse ->
result_json), flattened to one row. Runs on a Dask worker: plain arguments, plain result,
never raises for a bad bag (the row carries the error).
"""

from __future__ import annotations

import math
from pathlib import Path

from seat_common.cli import error_line
from seat_common.jsonable import jsonable

# JSON parts that are not one value per bag (kept in analyze_bag's JSON, not in the table)
SKIPPED = ("spectrum", "settings", "report", "counters", "bag")
UNPREFIXED = ("exposure",)  # their keys are columns as named (INTERFACES: a8_mps2, ...)


def flatten(doc: dict) -> dict:
    """Scalars and lists of the analyze_bag JSON as columns: ``floor.aw`` -> ``floor_aw``,
    ``condition.estimate.K1`` -> ``condition_estimate_K1``; the ``exposure`` keys as they
    are (``exposure_<key>`` if that name is taken).
    """
    row: dict = {}

    def put(name: str, value) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                put(f"{name}_{k}", v)
        else:
            row[name] = value

    for key, value in doc.items():
        if key in SKIPPED:
            continue
        if key in UNPREFIXED and isinstance(value, dict):
            for k, v in value.items():
                put(k if k not in doc and k not in row else f"{key}_{k}", v)
        else:
            put(key, value)
    return row


def _status(res, settings: dict, doc: dict) -> tuple[str, list[str]]:
    """The JSON's status/warnings when analyze_bag writes them, else the same rule."""
    from .. import status

    if "status" in doc:
        return str(doc["status"]), [str(w) for w in doc.get("warnings") or []]
    if not math.isfinite(res.peak_transmissibility):
        return "ERROR", ["no resonance found in the search band"]
    found = status.warnings(res, settings)
    return ("WARN" if found else "OK"), found


def bag_facts(path: Path) -> dict:
    """Start time, size and custom_data of a bag (what a row needs besides the analysis):
    from its metadata.yaml, else (a bare storage file) from the storage.
    """
    from seat_common import bag as bag_io

    files = [path] if path.is_file() else [f for f in path.rglob("*") if f.is_file()]
    facts: dict = {"size_bytes": sum(f.stat().st_size for f in files), "custom_data": None}
    if path.is_dir() and (path / "metadata.yaml").is_file():
        info = bag_io.read_metadata(path)
        facts["start_ns"] = int(info.start_ns) if info.message_count else 0
        facts["custom_data"] = info.custom_data
        return facts
    with bag_io.open_bag(path) as bag:
        facts["start_ns"] = int(bag.start_ns)
    return facts


def analyze_one(path: str, settings: dict, topics: dict) -> dict:
    """The row of one bag: ``error`` None and the flattened analysis, or ``error`` the
    one-line reason (any exception: one bad bag never stops a fleet). ``topics``:
    floor_topic, seat_topic, axis, excitation_topic as analyze_bag takes them.
    """
    from .. import cli_analyze_bag

    p = Path(path)
    out: dict = {"error": None, "start_ns": None, "size_bytes": None, "custom_data": None}
    try:
        out.update(bag_facts(p))
        data = cli_analyze_bag.read_bag(
            path,
            topics["floor_topic"],
            topics["seat_topic"],
            topics["axis"],
            topics["excitation_topic"],
        )
        res = cli_analyze_bag.analyse(data, settings)
        doc = jsonable(cli_analyze_bag.result_json(res, data, settings, path))
        level, warnings = _status(res, settings, doc)
        out.update(flatten(doc))
        out["status"], out["warnings"] = level, warnings
    except Exception as exc:
        out["status"], out["error"] = "ERROR", error_line(exc) or type(exc).__name__
    return out
