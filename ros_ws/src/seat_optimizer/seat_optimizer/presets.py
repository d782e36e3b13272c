"""Named override sets of the optimizer's defaults (the comfort problem with the paper's
pipeline settings), checked against the settings table when a config is made from them
(`config.OptimizerConfig.preset`). Plain data: importing it costs nothing (the demo reads
it)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

# the improved pipeline at the paper's budget of true simulations (30 samples + 50 verified):
# 20 LHS samples + 6 rounds x 5 infill + 30 verified = 80
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # the paper's configuration: its problem (TR, f) with the defaults (GA-BP, Table 3)
        "paper": MappingProxyType({"problem": "paper"}),
        "improved": MappingProxyType(
            {
                "surrogate": "gp",
                "gp_kernel": "matern32",
                "samples": 20,
                "infill_rounds": 6,
                "infill_points": 5,
                "verify_points": 30,
            }
        ),
    }
)
IMPROVED_OVERRIDES = PRESETS["improved"]
