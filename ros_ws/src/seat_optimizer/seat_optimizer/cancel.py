"""Cancellation of a run: the `cancel` callable every loop polls, and the exception it raises."""

from __future__ import annotations

from collections.abc import Callable

Cancel = Callable[[], bool]
Progress = Callable[[str, int, float], None]


class OptimizationCancelled(Exception):
    """Raised when the `cancel` callable returned True; carries where it stopped."""

    def __init__(self, stage: str, generation: int = 0):
        super().__init__(f"optimization cancelled during {stage} (generation {generation})")
        self.stage = stage
        self.generation = generation


def check_cancel(cancel: Cancel | None, stage: str, generation: int) -> None:
    """Raise OptimizationCancelled(stage, generation) if `cancel` says so."""
    if cancel is not None and cancel():
        raise OptimizationCancelled(stage, generation)
