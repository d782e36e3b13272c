"""The one error type of the bag layer, and one-line reasons."""

from __future__ import annotations


class BagError(Exception):
    """Any problem with a bag (missing, not a bag, corrupt, wrong topic/type, unwritable)."""

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message))


def one_line(text: object) -> str:
    return " ".join(str(text).split())


def reason(exc: BaseException) -> str:
    """An exception as a short reason (an OSError by its strerror)."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return one_line(exc) or type(exc).__name__


def reindex_hint(bag: object) -> str:
    return f"rebuild it with: record_bag --reindex {bag}"
