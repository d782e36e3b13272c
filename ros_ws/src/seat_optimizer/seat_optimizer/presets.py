"""The surrogate pipelines (`PIPELINES`, what the `pipeline` setting picks) and the named
override sets of the optimizer's defaults (`PRESETS`), checked against the settings table
when a config is made from them (`config.OptimizerConfig.preset`). Plain data: importing it
costs nothing (the demo reads it).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

# The pipelines: the values each gives the settings a config does not set itself
# (settings.with_pipeline). `improved` is the settings table's defaults (GP + infill: 20
# LHS samples + 6 rounds x 5 infill + 50 verified = 100 true simulations; NSGA-II runs of
# 300 generations starting from the simulated front, restricted to designs predicted to
# improve on the base seat, the last one with a population of 100; verified: the decision
# rule's design, then those adding the most hypervolume; one accuracy run), so it overrides
# nothing; `paper` is the paper's Table 3 pipeline (GA-BP with its safeguards, on the
# ratios to the problem's physical trend where it has one; 30 LHS samples, NSGA-II 50 x 100
# from random, 50 verified spread evenly = 80, no infill, the whole front, accuracy over 10
# training runs as Table 4) and what `pipeline = auto` stands for on the paper problem.
PIPELINES: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "improved": MappingProxyType({}),
        "paper": MappingProxyType(
            {
                "surrogate": "gabp",
                "samples": 30,
                "infill_rounds": 0,
                "infill_points": 10,
                "verify_points": 50,
                "verify_selection": "spread",
                "nsga_final_population": 0,  # Table 3's NSGA-II, 50 x 100 from random, every run
                "nsga_generations": 100,
                "nsga_start": "random",
                "front_region": "whole",
                "surrogate_sd_penalty": 1.0,
                "surrogate_trend": "physical",
                "accuracy_seeds": 10,  # Table 4: the average of 10 training runs
            }
        ),
    }
)

PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # the paper's configuration: its problem (TR, f) and its pipeline (GA-BP, Table 3)
        "paper": MappingProxyType({"problem": "paper", "pipeline": "paper"}),
        # GA-BP exactly as the paper trains it, without the safeguards (docs/optimizer.md)
        "paper_published": MappingProxyType(
            {
                "problem": "paper",
                "pipeline": "paper",
                "gabp_input_scale": "linear",
                "gabp_output_transform": "none",
                "gabp_output_layer": "linear",
                "gabp_weight_decays": "0",
                "gabp_selection_folds": 0,
                "gabp_ensemble": 1,
                "surrogate_sd_penalty": 0.0,
                "surrogate_trend": "none",
            }
        ),
        # GP + infill (the defaults' pipeline), on whatever problem is chosen
        "improved": MappingProxyType({"pipeline": "improved"}),
    }
)
IMPROVED_OVERRIDES = PRESETS["improved"]
