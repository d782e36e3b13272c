"""Named override sets of the optimizer's defaults (the comfort problem with the paper's
pipeline settings), checked against the settings table when a config is made from them
(`config.OptimizerConfig.preset`). Plain data: importing it costs nothing (the demo reads
it).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

# paper = the defaults (Table 3 with the GA-BP safeguards); paper_published = without them;
# the improved pipeline at the paper's budget of true simulations (30 samples + 50 verified):
# 20 LHS samples + 6 rounds x 5 infill + 30 verified = 80
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # the paper's configuration: its problem (TR, f) with the defaults (GA-BP, Table 3)
        "paper": MappingProxyType({"problem": "paper"}),
        # GA-BP exactly as the paper trains it, without the safeguards (docs/optimizer.md)
        "paper_published": MappingProxyType(
            {
                "problem": "paper",
                "gabp_input_scale": "linear",
                "gabp_output_transform": "none",
                "gabp_output_layer": "linear",
                "gabp_weight_decays": "0",
                "gabp_selection_folds": 0,
                "gabp_ensemble": 1,
                "surrogate_sd_penalty": 0.0,
            }
        ),
        "improved": MappingProxyType(
            {
                "surrogate": "gp",
                "gp_kernel": "matern32",
                "samples": 20,
                "infill_rounds": 6,
                "infill_points": 5,
                "verify_points": 30,
                # infill resolves the model's doubt by simulating where it proposes: no
                # pessimism, or NSGA-II keeps away from where it is unsure (HV ratio lower)
                "surrogate_sd_penalty": 0.0,
            }
        ),
    }
)
IMPROVED_OVERRIDES = PRESETS["improved"]
