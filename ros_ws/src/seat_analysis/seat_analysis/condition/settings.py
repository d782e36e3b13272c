"""The condition settings (analysis settings: analyzer parameters, analyze_bag -p), in
settings.yaml.
"""

from __future__ import annotations

from seat_common.settings import load_specs

CONDITION_SETTINGS = load_specs("seat_analysis.condition", "settings.yaml")
