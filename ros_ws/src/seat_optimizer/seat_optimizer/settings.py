"""The optimizer's settings: one table (name, default, unit, range, description) that the
node declares as parameters and `optimize --config` / `-p` read, with the checks of their
combinations. Problems and surrogates add their own settings to the table. Defaults = the
comfort problem with the improved pipeline (GP + infill); the paper's pipeline (Table 3) is
`presets.PIPELINES["paper"]`, applied by `pipeline` (auto: on the paper problem); one
validated set is a `config.OptimizerConfig`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

from seat_common.settings import SettingSpec, defaults, merge_settings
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

# ---- the seat model and the design space (every problem)
_SEAT = (
    SettingSpec(
        "friction",
        "equivalent",
        "-",
        "paper problem: friction model of the true model: none, equivalent "
        "(paper's linear friction damping), coulomb (nonlinear; objectives from a simulated "
        "rig sweep read by the seat_analysis estimator); the comfort problem always runs "
        "the friction model (coulomb)",
        choices=FRICTION_MODES,
    ),
    SettingSpec(
        "K1_min_N_per_mm",
        20.0,
        "N/mm",
        "lower bound of the air spring stiffness K1 (Eq. 16)",
        1.0,
        1000.0,
    ),
    SettingSpec("K1_max_N_per_mm", 90.0, "N/mm", "upper bound of K1", 1.0, 1000.0),
    SettingSpec(
        "C1_min_Ns_per_mm",
        1.0,
        "N s/mm",
        "lower bound of the damper coefficient C1 (Eq. 16 labels it C2)",
        0.001,
        100.0,
    ),
    SettingSpec("C1_max_Ns_per_mm", 15.0, "N s/mm", "upper bound of C1", 0.001, 100.0),
    SettingSpec(
        "K2_min_N_per_mm", 10.0, "N/mm", "lower bound of the cushion stiffness K2", 1.0, 1000.0
    ),
    SettingSpec("K2_max_N_per_mm", 50.0, "N/mm", "upper bound of K2", 1.0, 1000.0),
    SettingSpec(
        "C2_min_Ns_per_mm", 0.1, "N s/mm", "lower bound of the cushion damping C2", 0.001, 20.0
    ),
    SettingSpec("C2_max_Ns_per_mm", 3.0, "N s/mm", "upper bound of C2", 0.001, 20.0),
    SettingSpec(
        "f_low_hz",
        0.5,
        "Hz",
        "lower edge of the resonance search band (and of the coulomb sweep)",
        0.05,
        100.0,
    ),
    SettingSpec(
        "f_high_hz", 20.0, "Hz", "upper edge of the band (and of the coulomb sweep)", 0.1, 500.0
    ),
    SettingSpec(
        "seat_params_file",
        "",
        "-",
        "ROS 2 params YAML with the seat parameters besides the "
        "design variables (empty: the calibrated default seat, seat_sim SeatParams())",
    ),
    SettingSpec(
        "robust_load_masses_kg",
        "",
        "kg",
        "comma-separated test masses; with robust_"
        "suspension_heights_m every combination is a scenario and each objective is its "
        "worst case over them (empty: the base seat's load_mass only)",
    ),
    SettingSpec(
        "robust_suspension_heights_m",
        "",
        "m",
        "comma-separated suspension (seat) heights "
        "of the robustness scenarios (empty: the base seat's only)",
    ),
)
# ---- run: executor, sampling
_RUN = (
    SettingSpec(
        "workers",
        2,
        "-",
        "processes for true-model evaluations in coulomb mode (linear "
        "modes always run serially: a design costs less than starting a pool)",
        1,
        64,
    ),
    SettingSpec(
        "samples",
        20,
        "-",
        "designs sampled by Latin hypercube and simulated to train the surrogate (paper: 30)",
        4,
        10000,
    ),
    SettingSpec(
        "seed", 0, "-", "seed of every random choice (same seed, same result)", 0, 2**31 - 1
    ),
)
# ---- accuracy, NSGA-II, decision, verification / infill, reference, compute
_PIPELINE = (
    # ---- accuracy
    SettingSpec(
        "accuracy_seeds",
        1,
        "-",
        "independent training runs for the accuracy figures, besides the model optimised "
        "on (0: no CV / run spread; the paper pipeline: 10, Table 4; a GP's runs differ "
        "only in their hyperparameter restarts)",
        0,
        100,
    ),
    SettingSpec("cv_folds", 5, "-", "k of the repeated k-fold cross-validation", 2, 100),
    SettingSpec("cv_repeats", 2, "-", "repetitions of the k-fold partition (0: no CV)", 0, 100),
    SettingSpec(
        "holdout_samples",
        100,
        "-",
        "fresh true simulations (independent LHS) to test the surrogates on (0: none)",
        0,
        100000,
    ),
    # ---- NSGA-II
    SettingSpec("nsga_population", 50, "-", "NSGA-II population (paper: 50)", 4, 10000),
    SettingSpec("nsga_generations", 100, "-", "NSGA-II generations (paper: 100)", 1, 100000),
    SettingSpec(
        "nsga_crossover",
        0.9,
        "1",
        "SBX: probability that a mating pair is crossed (paper: 0.9)",
        0.0,
        1.0,
    ),
    SettingSpec("nsga_crossover_eta", 15.0, "1", "SBX distribution index eta_c", 1.0, 100.0),
    SettingSpec(
        "nsga_mutation",
        0.1,
        "1",
        "polynomial mutation probability (paper: 0.1), per "
        "variable or per individual (nsga_mutation_per)",
        0.0,
        1.0,
    ),
    SettingSpec(
        "nsga_mutation_eta",
        20.0,
        "1",
        "polynomial mutation distribution index eta_m",
        1.0,
        100.0,
    ),
    SettingSpec(
        "nsga_mutation_per",
        "variable",
        "-",
        "what nsga_mutation applies to: variable "
        "(PM(prob=1, prob_var=p)) or individual (pymoo's PM(prob=p))",
        choices=("variable", "individual"),
    ),
    SettingSpec(
        "surrogate_sd_penalty",
        0.0,
        "sd",
        "NSGA-II on a surrogate with a predictive sd (GA-BP ensemble, GP) minimises each "
        "objective at the prediction plus this many sds, and meets each limit on that "
        "pessimistic side (0: on the predictions; the paper pipeline: 1)",
        0.0,
        10.0,
    ),
    # ---- decision
    SettingSpec(
        "decision",
        "auto",
        "-",
        "rule picking one design from the front: knee, asf, improve (the lowest first "
        "objective among the designs no worse than the base seat in the other), auto (the "
        "problem's own: knee for paper, improve for comfort)",
        choices=DECISION_RULES,
    ),
    SettingSpec(
        "asf_weights",
        "0.5,0.5",
        "1",
        "ASF weights for (TR, f): a larger weight tolerates more of that objective",
    ),
    SettingSpec(
        "decide_on",
        "verified",
        "-",
        "front the rule picks from: verified (simulated "
        "values) or predicted (surrogate values, the paper's way)",
        choices=("verified", "predicted"),
    ),
    # ---- verification / infill
    SettingSpec(
        "verify_points",
        30,
        "-",
        "predicted-front designs simulated on the true model, "
        "spread evenly along the front (0: all of it; the paper pipeline: 50)",
        0,
        10000,
    ),
    SettingSpec(
        "infill_rounds",
        6,
        "-",
        "rounds of: NSGA-II on the surrogate, simulate the front, "
        "add to the training set, refit (0: none, the paper's pipeline)",
        0,
        100,
    ),
    SettingSpec(
        "infill_points", 5, "-", "front designs simulated and added per infill round", 1, 10000
    ),
    SettingSpec(
        "front_pool",
        "all_verified",
        "-",
        "verified designs the reported front is filtered "
        "from: all_verified (every surrogate-proposed design simulated in the run: infill "
        "rounds and the final verification, each with its prediction from the surrogate "
        "that proposed it) or final (the final verification only)",
        choices=("all_verified", "final"),
    ),
    SettingSpec(
        "infill_selection",
        "spread",
        "-",
        "which front designs an infill round simulates: "
        "spread (evenly along the front) or uncertainty (GP only: the largest predictive "
        "standard deviations, plus both extremes)",
        choices=("spread", "uncertainty"),
    ),
    # ---- reference / hypervolume
    SettingSpec(
        "reference_front",
        False,
        "-",
        "also run NSGA-II directly on the true model (linear modes) for the hypervolume ratio",
    ),
    SettingSpec(
        "reference_population",
        500,
        "-",
        "population of the reference run (10x the paper's 50)",
        4,
        100000,
    ),
    SettingSpec(
        "reference_generations",
        1000,
        "-",
        "generations of the reference run (10x the "
        "paper's 100; with the population: 100x the budget)",
        1,
        1000000,
    ),
    # ---- compute
    SettingSpec(
        "torch_threads",
        1,
        "-",
        "torch intra-op threads during the run (the networks are tiny: one thread is fastest)",
        1,
        64,
    ),
)

DEFAULT_PROBLEM = "comfort"  # the paper's problem is the preset `paper`
DEFAULT_SURROGATE = "gp"  # the improved pipeline's; the paper pipeline's is gabp

PIPELINE_SPEC = SettingSpec(
    "pipeline",
    "auto",
    "-",
    "surrogate pipeline the settings not set explicitly take: improved (the defaults: GP, "
    "20 LHS samples, 6 infill rounds x 5, 30 verified), paper (the paper's Table 3: GA-BP, "
    "30 samples, no infill, 50 verified, sd penalty 1, 10 accuracy runs), auto (the "
    "problem's own: paper for the paper problem, improved otherwise); a node parameter "
    "counts as set when it differs from its default",
    choices=("auto", *PIPELINES),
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
    specs = [_choice("problem", PROBLEMS, DEFAULT_PROBLEM), *_SEAT]
    for cls in PROBLEMS.classes():
        specs += cls.settings
    specs += [*_RUN, PIPELINE_SPEC, _choice("surrogate", SURROGATES, DEFAULT_SURROGATE)]
    for cls in SURROGATES.classes():
        specs += cls.settings
    specs += _PIPELINE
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
    evals = s["nsga_population"] * s["nsga_generations"]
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
