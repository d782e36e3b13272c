"""The condition settings (analysis settings: analyzer parameters, analyze_bag -p)."""

from __future__ import annotations

from seat_common.settings import SettingSpec, spec_table

CONDITION_SETTINGS = spec_table(
    SettingSpec(
        "damper_worn_pct",
        20.0,
        "%",
        "finding 'damper worn' when the identified C1 is this far below the baseline's",
        1.0,
        95.0,
    ),
    SettingSpec(
        "air_spring_leak_pct",
        15.0,
        "%",
        "finding 'air spring leaking' when the identified K1 is this far below the baseline's",
        1.0,
        95.0,
    ),
    SettingSpec(
        "resonance_shift_limit_pct",
        10.0,
        "%",
        "WARN when the resonance frequency moved this far from the baseline's",
        0.1,
        1000.0,
    ),
    SettingSpec(
        "damping_change_limit_pct",
        25.0,
        "%",
        "WARN when the damping ratio changed this much from the baseline's",
        0.1,
        1000.0,
    ),
    SettingSpec(
        "peak_change_limit_pct",
        15.0,
        "%",
        "WARN when the peak transmissibility changed this much from the baseline's",
        0.1,
        1000.0,
    ),
    SettingSpec(
        "identifier",
        "",
        "-",
        "identification plugin (entry point group seat_analysis.identifiers; empty = the "
        "first installed)",
    ),
)
