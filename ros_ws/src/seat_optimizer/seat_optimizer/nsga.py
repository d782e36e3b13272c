"""NSGA-II (pymoo) on a surrogate or directly on the true model, and the reference front.
How the settings map onto pymoo's SBX and PM operators: docs/optimizer.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem as PymooProblem
from pymoo.core.sampling import Sampling
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling

from .cancel import Cancel, check_cancel
from .problems import Problem, build_problem

REFERENCE_SEED = 20240611  # the reference front is the same for every run seed


class _OutputsProblem(PymooProblem):
    """pymoo Problem of a problem's outputs: objectives as F, constraints as G (g <= 0)."""

    def __init__(self, problem: Problem, extra_constraints: int = 0):
        super().__init__(
            n_var=problem.space.n_var,
            n_obj=problem.n_obj,
            n_ieq_constr=len(problem.constraints) + extra_constraints,
            xl=problem.space.xl,
            xu=problem.space.xu,
        )
        self.problem = problem
        self.n_evaluated = 0

    def _outputs(self, X) -> np.ndarray:
        raise NotImplementedError

    def _evaluate(self, X, out, *args, **kwargs):
        P = np.asarray(self._outputs(X), float)
        self.n_evaluated += len(X)
        out["F"] = P[:, : self.problem.n_obj]
        if self.problem.constraints:
            out["G"] = self.problem.violations(P)


class SurrogateProblem(_OutputsProblem):
    """NSGA-II on a surrogate's predictions of the problem's outputs. With sd_penalty k > 0
    and a surrogate with a predictive sd, on its pessimistic side: each objective and each
    `<=` limit at the prediction moved k sds up, each `>=` limit k sds down
    (`Surrogate.predict_shifted`), so a design the model is unsure of does not look good.
    With `caps` (one per objective) each objective as NSGA-II ranks it must be at most its
    cap too (front_region improving: the base seat's objectives).
    """

    def __init__(self, problem: Problem, surrogate, sd_penalty: float = 0.0, caps=None):
        self.caps = None if caps is None else np.asarray(caps, float)
        super().__init__(problem, 0 if self.caps is None else len(self.caps))
        self.surrogate = surrogate
        self.sd_penalty = float(sd_penalty) if getattr(surrogate, "has_std", False) else 0.0

    def _outputs(self, X) -> np.ndarray:
        if self.sd_penalty > 0:
            return self.surrogate.predict_shifted(X, self.sd_penalty)
        return self.surrogate.predict(X)

    def _evaluate(self, X, out, *args, **kwargs):
        self._evaluate_outputs(X, out)
        if self.caps is not None:  # objectives at most the caps (front_region improving)
            G = out["F"] - self.caps
            out["G"] = np.column_stack([out["G"], G]) if self.problem.constraints else G

    def _evaluate_outputs(self, X, out):
        if self.sd_penalty <= 0 or not self.problem.constraints:
            return super()._evaluate(X, out)
        up = np.asarray(self.surrogate.predict_shifted(X, self.sd_penalty), float)
        down = np.asarray(self.surrogate.predict_shifted(X, -self.sd_penalty), float)
        self.n_evaluated += len(X)
        out["F"] = up[:, : self.problem.n_obj]
        names = self.problem.output_names
        out["G"] = np.column_stack(
            [
                c.violation((up if c.sense == "<=" else down)[:, names.index(c.quantity.name)])
                for c in self.problem.constraints
            ]
        )


class TrueModelProblem(_OutputsProblem):
    """NSGA-II on the true model: the problem's vectorised evaluation where it has one,
    else through `evaluator` (a TrueModelEvaluator).
    """

    def __init__(self, problem: Problem, evaluator=None):
        super().__init__(problem)
        self.evaluator = evaluator

    def _outputs(self, X) -> np.ndarray:
        P = self.problem.evaluate_batch(X)
        if P is not None:
            return P
        if self.evaluator is None:
            raise ValueError(f"problem {self.problem.name!r} has no vectorised true model")
        return self.evaluator(X)


def nsga_settings(s: Mapping, population: int | None = None, generations: int | None = None):
    """The NSGA-II settings of an optimizer settings mapping (population and generations
    replaced when given).
    """
    return {
        "population": population or s["nsga_population"],
        "generations": generations or s["nsga_generations"],
        "crossover": s["nsga_crossover"],
        "crossover_eta": s["nsga_crossover_eta"],
        "mutation": s["nsga_mutation"],
        "mutation_eta": s["nsga_mutation_eta"],
        "mutation_per": s["nsga_mutation_per"],
    }


class StartSampling(Sampling):
    """pymoo's random initial population with its first rows replaced by `start` (designs
    known to be good, clipped to the bounds; at most the population).
    """

    def __init__(self, start):
        super().__init__()
        self.start = np.atleast_2d(np.asarray(start, float))

    def _do(self, problem, n_samples, *args, random_state=None, **kwargs):
        X = FloatRandomSampling().do(problem, n_samples, random_state=random_state).get("X")
        k = min(len(self.start), n_samples)
        X[:k] = np.clip(self.start[:k], problem.xl, problem.xu)
        return X


def _nsga2(settings: dict, start=None) -> NSGA2:
    if settings["mutation_per"] == "variable":
        mut = PM(prob=1.0, prob_var=settings["mutation"], eta=settings["mutation_eta"])
    else:
        mut = PM(prob=settings["mutation"], eta=settings["mutation_eta"])
    return NSGA2(
        pop_size=settings["population"],
        sampling=FloatRandomSampling() if start is None or not len(start) else StartSampling(start),
        crossover=SBX(prob=settings["crossover"], eta=settings["crossover_eta"]),
        mutation=mut,
        eliminate_duplicates=True,
    )


def run_nsga2(
    problem: PymooProblem,
    settings: dict,
    seed: int,
    stage: str = "nsga2",
    progress: Callable[[int, float], None] | None = None,
    cancel: Cancel | None = None,
    start=None,
):
    """NSGA-II (pymoo, ask/advance loop) -> (X, F) of the final non-dominated set, sorted by
    the first objective; the initial population random, or starting from the designs
    `start`. `cancel` is polled before every generation; `progress(generation, fraction)`
    after.
    """
    algo = _nsga2(settings, start)
    n_gen = settings["generations"]
    algo.setup(problem, termination=("n_gen", n_gen), seed=int(seed), verbose=False)
    gen = 0
    while algo.has_next():
        check_cancel(cancel, stage, gen)
        algo.next()
        gen += 1
        if progress is not None:
            progress(gen, gen / n_gen)
    res = algo.result()
    if res.X is None:  # no feasible design found
        return np.zeros((0, problem.n_var)), np.zeros((0, problem.n_obj))
    X, F = np.atleast_2d(res.X), np.atleast_2d(res.F)
    order = np.argsort(F[:, 0], kind="stable")
    return X[order], F[order]


_REFERENCE_CACHE: dict = {}


def reference_front(
    settings: Mapping,
    progress: Callable[[int, float], None] | None = None,
    cancel: Cancel | None = None,
):
    """(X, F, seconds) of NSGA-II run directly on the vectorised true model with
    reference_population x reference_generations; cached per problem and settings within
    the process (seed fixed: REFERENCE_SEED).
    """
    problem = build_problem(settings)
    nsga = nsga_settings(
        settings, settings["reference_population"], settings["reference_generations"]
    )
    key = (problem, tuple(sorted(nsga.items())))
    if key in _REFERENCE_CACHE:
        return _REFERENCE_CACHE[key]
    t0 = time.perf_counter()
    X, F = run_nsga2(TrueModelProblem(problem), nsga, REFERENCE_SEED, "reference", progress, cancel)
    out = (X, F, time.perf_counter() - t0)
    _REFERENCE_CACHE[key] = out
    return out
