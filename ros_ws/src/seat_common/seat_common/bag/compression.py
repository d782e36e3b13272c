"""rosbag2's zstd message and file compression (for either storage)."""

from __future__ import annotations

from pathlib import Path


def compress_message(data: bytes | memoryview) -> bytes:
    """One message payload as a zstd frame (compression_mode: message)."""
    import zstandard

    return zstandard.compress(bytes(data))


def compress_file(path: Path) -> None:
    """A finished storage file -> ``path.zstd``, the original removed (compression_mode:
    file).
    """
    import zstandard

    target = path.with_name(path.name + ".zstd")
    try:
        with open(path, "rb") as src, open(target, "xb") as dst:
            zstandard.ZstdCompressor().copy_stream(src, dst)
    except BaseException:
        target.unlink(missing_ok=True)
        raise
    path.unlink()
