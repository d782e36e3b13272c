"""Seat condition against a baseline: an aligned record (record), identification plugins
(plugins), the baseline (baseline), the assessment (assess). Submodules are imported by
their users (record and assess need the analysis pipeline, which imports the settings here).
"""

from __future__ import annotations

from .settings import CONDITION_SETTINGS

__all__ = ["CONDITION_SETTINGS"]
