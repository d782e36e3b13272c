"""What every stage of a run shares: settings, problem, surrogate class, random streams,
the true-model evaluator, progress, cancel, timings and simulation counts.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..cancel import Cancel, Progress
from ..config import OptimizerConfig
from ..executors import TrueModelEvaluator
from ..fronts import select
from ..parsing import parse_list
from ..problems import Problem
from ..surrogates import SURROGATES, Surrogate
from ..surrogates.closed_form import WithClosedForms
from ..surrogates.trend import WithTrend

MODEL_SEED_LIMIT = 2**31 - 1000000  # model seeds plus their offsets stay below 2^31


class Tracker:
    """Maps per-stage progress onto one overall fraction in [0, 1]."""

    def __init__(self, callback: Progress | None, weights: dict[str, float]):
        self.callback = callback
        total = sum(weights.values()) or 1.0
        self.weights = {k: v / total for k, v in weights.items()}
        self.done = 0.0

    def report(self, stage: str, generation: int, fraction: float, key: str | None = None):
        if self.callback is None:
            return
        w = self.weights.get(key or stage, 0.0)
        self.callback(stage, int(generation), float(min(1.0, self.done + w * fraction)))

    def finish(self, key: str):
        self.done = min(1.0, self.done + self.weights.get(key, 0.0))

    @classmethod
    def for_run(cls, callback: Progress | None, config: OptimizerConfig) -> Tracker:
        return cls(
            callback,
            {
                "baseline": 0.01,
                "sampling": 0.05,
                "holdout": 0.03,
                "surrogate": 0.3,
                "optimize": 0.45 if config.infill_rounds else 0.35,
                "verification": 0.05,
                "reference": 0.3 if config.reference_front else 0.0,
            },
        )


@dataclass(frozen=True)
class RunSeeds:
    """Independent random streams spawned from the run's seed (numpy SeedSequence): LHS
    samples, hold-out LHS, CV partitions, one NSGA-II seed per run, and the surrogates'
    streams by name ("torch", "model"; `Surrogate.seed_stream`).
    """

    lhs: np.random.SeedSequence
    holdout: np.random.SeedSequence
    cv: np.random.SeedSequence
    nsga: tuple[int, ...]
    streams: dict[str, int]

    @classmethod
    def from_seed(cls, seed: int, nsga_runs: int) -> RunSeeds:
        s_lhs, s_hold, s_cv, s_torch, s_nsga, s_model = np.random.SeedSequence(seed).spawn(6)
        return cls(
            s_lhs,
            s_hold,
            s_cv,
            tuple(int(v) for v in s_nsga.generate_state(nsga_runs)),
            {
                "torch": int(s_torch.generate_state(1)[0]),
                "model": int(s_model.generate_state(1)[0] % MODEL_SEED_LIMIT),
            },
        )

    def surrogate_seed(self, surrogate: type[Surrogate]) -> int:
        return self.streams[surrogate.seed_stream]


@dataclass
class RunContext:
    config: OptimizerConfig
    problem: Problem
    evaluate: TrueModelEvaluator
    tracker: Tracker
    seeds: RunSeeds
    cancel: Cancel | None = None
    baseline_objectives: np.ndarray | None = None  # set by the sample stage
    timing: dict[str, float] = field(default_factory=dict)
    counts: dict = field(
        default_factory=lambda: dict.fromkeys(
            ("baseline", "samples", "holdout", "infill", "verification"), 0
        )
    )

    @classmethod
    def create(
        cls,
        config: OptimizerConfig,
        problem: Problem,
        evaluator: TrueModelEvaluator,
        progress: Progress | None = None,
        cancel: Cancel | None = None,
    ) -> RunContext:
        return cls(
            config,
            problem,
            evaluator,
            Tracker.for_run(progress, config),
            RunSeeds.from_seed(config.seed, config.infill_rounds + 1),
            cancel,
        )

    @property
    def surrogate(self) -> type[Surrogate]:
        return SURROGATES[self.config.surrogate]

    @property
    def asf_weights(self) -> list[float]:
        return parse_list("asf_weights", self.config.asf_weights, "1")

    @property
    def decision_rule(self) -> str:
        """The `decision` setting, `auto` resolved to the problem's own rule."""
        rule = self.config.decision
        return self.problem.decision if rule == "auto" else rule

    def select(self, F) -> int:
        """The decision rule's pick from objectives F."""
        return select(F, self.decision_rule, self.asf_weights, self.baseline_objectives)

    @property
    def n_runs(self) -> int:
        """NSGA-II runs on the surrogate: one per infill round and the final one."""
        return self.config.infill_rounds + 1

    def simulated_region(self, P) -> np.ndarray:
        """Rows of a predicted front (predicted outputs P) that infill rounds and the
        verification spread their simulations over: all of them, or with front_region =
        improving those predicted to improve on the base seat in every objective (the
        region the hypervolume counts and the improve rule picks from; all rows when
        none is).
        """
        P = np.atleast_2d(np.asarray(P, float))
        rows = np.arange(len(P))
        if self.config.front_region != "improving" or self.baseline_objectives is None:
            return rows
        base = np.asarray(self.baseline_objectives, float)
        better = np.all(P[:, : len(base)] < base, axis=1)
        return rows[better] if better.any() else rows

    @property
    def exact_outputs(self) -> np.ndarray:
        """Indices of the outputs NSGA-II sees exactly (the problem's closed forms, with
        closed_forms = exact); the surrogate models the others (`modelled`).
        """
        if self.config.closed_forms != "exact":
            return np.zeros(0, int)
        names = self.problem.output_names
        return np.array([j for j, n in enumerate(names) if n in self.problem.closed_form], int)

    @property
    def modelled(self) -> np.ndarray:
        """Indices of the outputs the surrogate models."""
        exact = set(self.exact_outputs.tolist())
        return np.array([j for j in range(len(self.problem.outputs)) if j not in exact], int)

    @property
    def trend_columns(self) -> np.ndarray:
        """Positions among the `modelled` outputs of those with a physical trend (with
        surrogate_trend = physical and a problem that has one for its evaluation).
        """
        if self.config.surrogate_trend != "physical" or not self.problem.trend:
            return np.zeros(0, int)
        names = [self.problem.output_names[j] for j in self.modelled]
        return np.array([names.index(n) for n in self.problem.trend if n in names], int)

    def trend_of(self, X) -> np.ndarray:
        """The physical trend of designs X at `trend_columns` (the problem's `trend` order)."""
        T = self.evaluate.trend(X, self.cancel)  # through the run's executor
        names = [self.problem.output_names[j] for j in self.modelled]
        order = [self.problem.trend.index(names[c]) for c in self.trend_columns]
        return T[:, order]

    def with_trend(self, model: Surrogate) -> Surrogate:
        """`model` (fitted on the trend ratios) predicting the outputs, when there is a trend."""
        cols = self.trend_columns
        return WithTrend(model, self.trend_of, cols) if len(cols) else model

    def with_closed_forms(self, model: Surrogate) -> Surrogate:
        """`model` (fitted on the `modelled` outputs) completed with the exact ones."""
        exact = self.exact_outputs
        if not len(exact):
            return model
        return WithClosedForms(model, self.problem, self.modelled, exact)

    def fit_surrogate(self, X, Y, seed_offset: int = 0) -> Surrogate:
        """A model of the run's surrogate kind on (X, Y), seeded from its stream."""
        seed = self.seeds.surrogate_seed(self.surrogate) + seed_offset
        model = self.surrogate.create(self.config, self.problem.space.bounds, seed)
        Y = np.asarray(Y, float)[:, self.modelled]
        return self.with_closed_forms(self.with_trend(model).fit(X, Y, cancel=self.cancel))

    @contextmanager
    def timed(self, key: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timing[key] = time.perf_counter() - t0
