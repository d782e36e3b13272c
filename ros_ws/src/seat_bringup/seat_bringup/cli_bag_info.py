"""`bag_info BAG`: what `ros2 bag info` prints (files, size, storage, duration, start and end,
message count, each topic's type, count and serialization format), read through
seat_common.bag; `--json` for a machine-readable form.
"""

from __future__ import annotations

import json
import sys
from datetime import UTC, datetime
from pathlib import Path

from seat_common.bag import BagError, open_bag
from seat_common.bag.metadata import read_metadata
from seat_common.cli import CliParser, print_error

PROG = "bag_info"
_STORAGE_BY_SUFFIX = {".mcap": "mcap", ".db3": "sqlite3"}


def bag_info(path: str | Path) -> dict:
    """The summary of a bag directory (or a bare .mcap/.db3 file); BagError if unreadable."""
    p = Path(path)
    meta = read_metadata(p) if (p / "metadata.yaml").is_file() else None
    with open_bag(p) as reader:
        topics, counts = reader.topics, reader.message_counts
        start, end = reader.start_ns, reader.end_ns
        formats = {}
        for t in meta.topics if meta else ():
            formats[t.name] = t.serialization_format
    if p.is_dir():
        files = (
            [p / f for f in meta.files]
            if meta
            else sorted(p.glob("*.mcap")) + sorted(p.glob("*.db3"))
        )
    else:
        files = [p]
    storage = meta.storage if meta else _STORAGE_BY_SUFFIX.get(p.suffix, "")
    return {
        "files": [f.name for f in files],
        "size_bytes": sum(f.stat().st_size for f in files if f.is_file()),
        "storage": storage,
        "compression": f"{meta.compression_format} {meta.compression_mode}".strip() if meta else "",
        "duration_s": (end - start) / 1e9,
        "start_ns": start,
        "end_ns": end,
        "messages": sum(counts.values()),
        "topics": [
            {
                "topic": name,
                "type": msgtype,
                "count": counts.get(name, 0),
                "serialization_format": formats.get(name, "cdr"),
            }
            for name, msgtype in topics.items()
        ],
    }


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def _time(ns: int) -> str:
    t = datetime.fromtimestamp(ns / 1e9, tz=UTC)
    return f"{t:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000:09d} ({ns / 1e9:.9f})"


def text(info: dict) -> str:
    lines = [
        f"Files:             {', '.join(info['files'])}",
        f"Bag size:          {_size(info['size_bytes'])}",
        f"Storage id:        {info['storage']}",
        f"Compression:       {info['compression'] or 'none'}",
        f"Duration:          {info['duration_s']:.9f}s",
        f"Start:             {_time(info['start_ns'])}",
        f"End:               {_time(info['end_ns'])}",
        f"Messages:          {info['messages']}",
    ]
    for i, t in enumerate(info["topics"]):
        label = "Topic information: " if i == 0 else " " * 19
        lines.append(
            f"{label}Topic: {t['topic']} | Type: {t['type']} | Count: {t['count']} | "
            f"Serialization Format: {t['serialization_format']}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = CliParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", help="bag directory (or a .mcap/.db3 file)")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    try:
        info = bag_info(args.bag)
    except (BagError, OSError) as exc:
        return print_error(PROG, exc)
    print(json.dumps(info, indent=2) if args.json else text(info))
    return 0


if __name__ == "__main__":
    sys.exit(main())
