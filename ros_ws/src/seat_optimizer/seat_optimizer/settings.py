"""The optimizer's settings: one table (name, default, unit, range, description; the
settings_*.yaml files) that the node declares as parameters and `optimize --config` / `-p`
read, with the checks of their combinations. Problems and surrogates add their own settings
to the table. Defaults = the comfort problem with the improved pipeline (GP + infill); the
paper's pipeline (Table 3) is `presets.PIPELINES["paper"]`, applied by `pipeline` (auto: on
the paper problem); one validated set is a `config.OptimizerConfig`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

from seat_common.settings import SettingSpec, defaults, load_specs, merge_settings
from seat_sim.params import FRICTION_MODES

from .fronts import DECISION_RULES
from .parsing import parse_list
from .presets import PIPELINES
from .problems import PROBLEMS
from .surrogates import SURROGATES

__all__ = [
    "OPTIMIZER_SETTINGS",
    "check_settings",
    "default_settings",
    "pipeline_of",
    "with_pipeline",
]

DEFAULT_PROBLEM = "comfort"  # the paper's problem is the preset `paper`
DEFAULT_SURROGATE = "gp"  # the improved pipeline's; the paper pipeline's is gabp

# the seat model and the design space (every problem)
_SEAT = load_specs(
    "seat_optimizer", "settings_seat.yaml", {"friction": {"choices": FRICTION_MODES}}
)
# run: executor, sampling; the pipeline
_RUN = load_specs(
    "seat_optimizer", "settings_run.yaml", {"pipeline": {"choices": ("auto", *PIPELINES)}}
)
PIPELINE_SPEC = _RUN["pipeline"]
# accuracy, NSGA-II, decision, verification / infill, reference, compute
_PIPELINE = load_specs(
    "seat_optimizer", "settings_pipeline.yaml", {"decision": {"choices": DECISION_RULES}}
)

# refusal limits of the combined sizes (each setting's own range is in the table)
MAX_SURROGATE_EVALS = 1e7  # NSGA-II: population x generations per run
MAX_REFERENCE_EVALS = 1e8  # reference NSGA-II on the exact model
MAX_SCENARIOS = 100


def _choice(what: str, registry, default: str) -> SettingSpec:
    """The setting that picks a registered class; its choices are the registry's names."""
    return SettingSpec(
        what,
        default,
        "-",
        "; ".join(f"{name}: {cls.summary}" for name, cls in zip(registry, registry.classes())),
        choices=registry.names(),
    )


def _build_table() -> dict[str, SettingSpec]:
    specs = [_choice("problem", PROBLEMS, DEFAULT_PROBLEM), *_SEAT.values()]
    for cls in PROBLEMS.classes():
        specs += cls.settings
    specs += [*_RUN.values(), _choice("surrogate", SURROGATES, DEFAULT_SURROGATE)]
    for cls in SURROGATES.classes():
        specs += cls.settings
    specs += _PIPELINE.values()
    table: dict[str, SettingSpec] = {}
    for spec in specs:
        if spec.name in table and table[spec.name] != spec:
            raise ValueError(f"optimizer setting {spec.name!r} is declared twice, differently")
        table[spec.name] = spec
    return table


class _SettingsTable(Mapping[str, SettingSpec]):
    """name -> SettingSpec of every optimizer setting, rebuilt when a problem or surrogate
    is registered.
    """

    def __init__(self) -> None:
        self._versions: tuple[int, int] | None = None
        self._table: dict[str, SettingSpec] = {}

    def _current(self) -> dict[str, SettingSpec]:
        versions = (PROBLEMS.version, SURROGATES.version)
        if versions != self._versions:
            self._table = _build_table()
            self._versions = versions
        return self._table

    def __getitem__(self, name: str) -> SettingSpec:
        return self._current()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._current())

    def __len__(self) -> int:
        return len(self._current())

    def __repr__(self) -> str:
        return f"OPTIMIZER_SETTINGS({', '.join(self)})"


OPTIMIZER_SETTINGS: Mapping[str, SettingSpec] = _SettingsTable()


def default_settings() -> dict:
    return defaults(OPTIMIZER_SETTINGS)


def pipeline_of(values: Mapping) -> str:
    """The pipeline `values` run: its `pipeline` setting, `auto` resolved by the problem."""
    name = values.get("pipeline", PIPELINE_SPEC.default)
    problem = values.get("problem", DEFAULT_PROBLEM)
    if name == "auto" and problem in PROBLEMS:
        return PROBLEMS[problem].pipeline
    return name


def with_pipeline(values: Mapping) -> dict:
    """`values` (the settings set explicitly) over their pipeline's (PIPELINES), so that the
    paper problem runs the paper's pipeline unless told otherwise.
    """
    return {**PIPELINES.get(pipeline_of(values), {}), **values}


def check_settings(values: Mapping) -> dict:
    """A complete, validated settings dict: `values` (the settings set explicitly) over
    their pipeline's, over the defaults; ValueError with a reason.
    """
    merged = merge_settings(with_pipeline(values), OPTIMIZER_SETTINGS, "optimizer")
    _check_combined(merged)
    return merged


def _check_combined(s: dict) -> None:
    for v in ("K1", "C1", "K2", "C2"):
        unit = "N_per_mm" if v[0] == "K" else "Ns_per_mm"
        lo, hi = s[f"{v}_min_{unit}"], s[f"{v}_max_{unit}"]
        if not lo < hi:
            raise ValueError(f"{v}_min_{unit} ({lo:g}) must be below {v}_max_{unit} ({hi:g})")
    if s["f_low_hz"] >= s["f_high_hz"]:
        raise ValueError(
            f"f_low_hz ({s['f_low_hz']:g}) must be below f_high_hz ({s['f_high_hz']:g})"
        )
    w = parse_list("asf_weights", s["asf_weights"], "1", 0.0)
    if len(w) != 2 or not all(x > 0 for x in w):
        raise ValueError(
            f"asf_weights must be two positive numbers (TR, f), got {s['asf_weights']!r}"
        )
    masses = parse_list("robust_load_masses_kg", s["robust_load_masses_kg"], "kg", 1.0, 300.0)
    heights = parse_list(
        "robust_suspension_heights_m", s["robust_suspension_heights_m"], "m", 0.005, 2.0
    )
    n_scen = max(1, len(masses)) * max(1, len(heights))
    if n_scen > MAX_SCENARIOS:
        raise ValueError(f"{n_scen} robustness scenarios is too many (at most {MAX_SCENARIOS})")
    n = s["samples"]
    if s["cv_repeats"] > 0 and s["cv_folds"] > n:
        raise ValueError(f"cv_folds ({s['cv_folds']}) cannot exceed samples ({n})")
    if s["cv_repeats"] > 0 and n - math.ceil(n / s["cv_folds"]) < 3:
        raise ValueError(
            f"{n} samples in {s['cv_folds']} folds leave fewer than 3 training samples per fold"
        )
    n_train_max = n + s["infill_rounds"] * s["infill_points"]
    models = s["accuracy_seeds"] * (s["cv_folds"] * s["cv_repeats"] + 1)
    SURROGATES[s["surrogate"]].check_settings(s, n_train_max, models)
    evals = max(s["nsga_population"], s["nsga_final_population"]) * s["nsga_generations"]
    if evals > MAX_SURROGATE_EVALS:
        raise ValueError(
            f"NSGA-II population x generations = {evals:.3g} exceeds {MAX_SURROGATE_EVALS:.0e}"
        )
    if s["infill_points"] > s["nsga_population"]:
        raise ValueError(
            f"infill_points ({s['infill_points']}) cannot exceed the NSGA-II "
            f"population ({s['nsga_population']})"
        )
    if s["reference_front"]:
        ref = s["reference_population"] * s["reference_generations"]
        if ref > MAX_REFERENCE_EVALS:
            raise ValueError(
                f"reference population x generations = {ref:.3g} exceeds {MAX_REFERENCE_EVALS:.0e}"
            )
    PROBLEMS[s["problem"]].check_settings(s)
