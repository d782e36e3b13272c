"""Comma-separated number lists of the string settings (robust scenarios, ASF weights)."""

from __future__ import annotations

from seat_common.settings import check_number


def parse_list(
    name: str,
    text: str,
    unit: str = "-",
    minimum: float | None = None,
    maximum: float | None = None,
) -> list[float]:
    """Comma-separated numbers (empty -> []), each range-checked; ValueError with a reason."""
    try:
        vals = [float(t) for t in str(text).replace(" ", "").split(",") if t]
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, got {text!r}") from None
    for v in vals:
        check_number(f"a value of {name}", v, unit, minimum, maximum)
    return vals
