"""Extension points of the optimizer: a third surrogate and a second (constrained) problem,
each defined and registered here, join the settings table and run through the pipeline.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from seat_common.settings import SettingSpec
from seat_common.topics import STANDARD_GRAVITY
from seat_optimizer import pipeline as pl
from seat_optimizer.problems import PROBLEMS, Constraint, Quantity, build_problem
from seat_optimizer.problems.paper import PaperProblem
from seat_optimizer.settings import OPTIMIZER_SETTINGS
from seat_optimizer.space import design_from_dict
from seat_optimizer.surrogates import SURROGATES, Surrogate

pytestmark = pytest.mark.unit

SMALL = {
    "problem": "paper",
    "samples": 20,
    "accuracy_seeds": 2,
    "cv_folds": 4,
    "cv_repeats": 1,
    "holdout_samples": 30,
    "nsga_population": 16,
    "nsga_generations": 10,
    "verify_points": 8,
}


class QuadraticSurrogate(Surrogate):
    """A full quadratic polynomial per output on designs scaled to [0, 1]^d, fitted by
    ridge-regularised least squares.
    """

    name = "quadratic"
    summary = "ridge least-squares quadratic polynomial"
    settings = (
        SettingSpec("quadratic_ridge", 1e-6, "1", "ridge penalty of the quadratic fit", 0.0, 10.0),
    )

    def __init__(self, bounds, ridge: float) -> None:
        self.lo, self.hi = (np.asarray(b, float) for b in bounds)
        self.ridge = ridge

    @classmethod
    def create(cls, settings, bounds, seed):
        return cls(bounds, settings["quadratic_ridge"])

    def features(self, X) -> np.ndarray:
        U = (np.atleast_2d(np.asarray(X, float)) - self.lo) / (self.hi - self.lo)
        d = U.shape[1]
        cross = [U[:, i] * U[:, j] for i in range(d) for j in range(i, d)]
        return np.column_stack([np.ones(len(U)), U, *cross])

    def fit(self, X, Y, progress=None, cancel=None):
        A = self.features(X)
        self.coef = np.linalg.solve(
            A.T @ A + self.ridge * np.eye(A.shape[1]), A.T @ np.asarray(Y, float)
        )
        return self

    def predict(self, X, return_std=False):
        if return_std:
            raise ValueError("no predictive standard deviation")
        return self.features(X) @ self.coef


SAG = Quantity("sag_mm", "mm", "s", "static cushion sag under the test mass")


@dataclass(frozen=True)
class SagLimitedProblem(PaperProblem):
    """The paper's objectives, with the cushion's static sag m g / K2 limited."""

    name: ClassVar[str] = "sag_limited"
    summary: ClassVar[str] = "the paper's objectives with a cushion sag limit"
    settings: ClassVar[tuple[SettingSpec, ...]] = (
        SettingSpec("sag_cap_mm", 25.0, "mm", "largest static cushion sag", 1.0, 200.0),
    )
    limit_mm: float = 25.0

    @property
    def constraints(self):  # type: ignore[override]
        return (Constraint(SAG, self.limit_mm, "<=", "a test's limit"),)

    @classmethod
    def from_settings(cls, s):
        paper = PaperProblem.from_settings(s)
        return cls(paper.model, paper.space, s["sag_cap_mm"])

    def sag_mm(self, X) -> np.ndarray:
        return self.model.base.load_mass * STANDARD_GRAVITY / np.atleast_2d(X)[:, 2]

    def evaluate(self, x) -> np.ndarray:
        return np.append(super().evaluate(x), self.sag_mm(x)[0])

    def evaluate_batch(self, X):
        return np.column_stack([super().evaluate_batch(X), self.sag_mm(X)])


@pytest.fixture
def quadratic():
    SURROGATES.register(QuadraticSurrogate)
    yield QuadraticSurrogate
    SURROGATES.unregister("quadratic")


@pytest.fixture
def sag_limited():
    PROBLEMS.register(SagLimitedProblem)
    yield SagLimitedProblem
    PROBLEMS.unregister("sag_limited")


def test_a_registered_surrogate_joins_the_settings_table(quadratic):
    spec = OPTIMIZER_SETTINGS["surrogate"]
    assert spec.choices == ("gabp", "gp", "quadratic")
    assert "quadratic: ridge least-squares quadratic polynomial" in spec.description
    assert OPTIMIZER_SETTINGS["quadratic_ridge"].default == 1e-6
    assert pl.OptimizerConfig(surrogate="quadratic", quadratic_ridge=0.1).quadratic_ridge == 0.1
    with pytest.raises(ValueError, match="already registered"):
        SURROGATES.register(type("Other", (QuadraticSurrogate,), {}))


def test_an_unregistered_surrogate_is_refused():
    assert "quadratic" not in OPTIMIZER_SETTINGS["surrogate"].choices
    with pytest.raises(ValueError, match="surrogate must be one of gabp, gp"):
        pl.OptimizerConfig(surrogate="quadratic")
    with pytest.raises(ValueError, match="unknown optimizer setting 'quadratic_ridge'"):
        pl.OptimizerConfig(quadratic_ridge=0.1)


def test_the_pipeline_runs_a_third_surrogate(quadratic):
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, "surrogate": "quadratic", "seed": 3})
    res = pl.run_optimization(cfg)
    sur = res["surrogate"]
    assert sur["model"] == "quadratic" and res["config"]["quadratic_ridge"] == 1e-6
    # the generic assessment: CV over 2 runs x 4 folds, hold-out on 30 fresh designs
    assert sur["cv"]["runs"] == 2 and sur["cv"]["folds"] == 4 and sur["holdout"]["n"] == 30
    assert sur["f_hz"]["r2"] > 0.6  # f is smooth: out of sample, a quadratic follows it
    # the model is a real least-squares fit of the samples
    X = np.array([design_from_dict(r) for r in res["sample_designs"]])
    Y = np.array([[r["tr"], r["f_hz"]] for r in res["sample_designs"]])
    model = QuadraticSurrogate.create(cfg, build_problem(cfg).space.bounds, 0).fit(X, Y)
    np.testing.assert_allclose(
        [res["predicted_front"][0]["tr"], res["predicted_front"][0]["f_hz"]],
        model.predict(design_from_dict(res["predicted_front"][0]))[0],
        rtol=1e-9,
    )
    lstsq = np.linalg.lstsq(model.features(X), Y, rcond=None)[0]
    np.testing.assert_allclose(model.features(X) @ model.coef, model.features(X) @ lstsq, atol=1e-4)
    problem = build_problem(cfg)
    for row in res["pareto_front"]:  # every front design was simulated
        assert [row["tr"], row["f_hz"]] == list(problem.evaluate(design_from_dict(row)))
    assert res["selected"]["source"] == "verification"


def test_a_second_problem_with_a_constraint(sag_limited):
    assert OPTIMIZER_SETTINGS["problem"].choices == ("comfort", "paper", "sag_limited")
    cfg = pl.OptimizerConfig.from_mapping(
        {**SMALL, "problem": "sag_limited", "surrogate": "gp", "gp_restarts": 0, "seed": 1}
    )
    res = pl.run_optimization(cfg)
    problem = build_problem(cfg)
    assert problem.output_names == ("tr", "f_hz", "sag_mm")
    k2_min = problem.model.base.load_mass * STANDARD_GRAVITY / 25.0
    assert res["pareto_front"]
    for row in res["pareto_front"]:  # only designs that meet the limit on the true model
        assert row["sag_mm"] <= 25.0 and row["K2_N_per_mm"] >= k2_min
        assert list(problem.evaluate(design_from_dict(row))) == [
            row["tr"],
            row["f_hz"],
            row["sag_mm"],
        ]
        assert "sag_mm_predicted" in row
    (c,) = res["constraints"]
    assert c["name"] == "sag_mm" and c["limit"] == 25.0 and c["met"]
    assert c["value"] == res["selected"]["simulated"]["sag_mm"]
    assert set(res["surrogate"]["holdout"]) >= {"tr", "f_hz", "sag_mm"}
    # the unconstrained optimum would sit at the smallest K2 (the paper problem's front)
    paper = pl.run_optimization(cfg.replace(problem="paper"))
    assert min(r["K2_N_per_mm"] for r in paper["pareto_front"]) < k2_min


@dataclass(frozen=True)
class SagExactProblem(SagLimitedProblem):
    """SagLimitedProblem that declares its sag a closed form."""

    name: ClassVar[str] = "sag_exact"
    closed_form: ClassVar[tuple[str, ...]] = ("sag_mm",)

    def evaluate_closed_form(self, X) -> np.ndarray:
        return self.sag_mm(X)[:, None]


@pytest.mark.parametrize("surrogate", ["gp", "gabp"])
def test_closed_form_outputs_are_exact_on_the_predicted_front(surrogate):
    PROBLEMS.register(SagExactProblem)
    try:
        cfg = pl.OptimizerConfig.from_mapping(
            {**SMALL, "problem": "sag_exact", "surrogate": surrogate, "gp_restarts": 0}
            | {"seed": 2, "ga_generations": 10, "bp_epochs": 50, "gabp_ensemble": 2}
        )
        exact = pl.run_optimization(cfg)
        learned = pl.run_optimization(cfg.replace(closed_forms="surrogate"))
    finally:
        PROBLEMS.unregister("sag_exact")
    problem = SagExactProblem.from_settings(cfg)
    sur = exact["surrogate"]
    assert sur["closed_form"] == ["sag_mm"] and set(sur["r2"]) == {"tr", "f_hz"}
    assert sur["fitted"]["closed_form"] == ["sag_mm"]
    assert set(sur["holdout"]) >= {"tr", "f_hz"} and "sag_mm" not in sur["holdout"]
    for row in exact["predicted_front"]:  # NSGA-II saw the true sag: the limit met exactly
        x = design_from_dict(row)
        assert row["sag_mm"] == problem.sag_mm(x)[0] <= 25.0
        assert row["sag_mm_sd"] == 0.0 and row["tr_sd"] > 0.0
    for row in exact["pareto_front"]:
        assert row["sag_mm_error_pct"] == pytest.approx(0.0, abs=1e-12)
    # modelled like the others, the sag is a prediction with an error
    assert "closed_form" not in learned["surrogate"] and "sag_mm" in learned["surrogate"]["r2"]
    errors = [row["sag_mm_error_pct"] for row in learned["pareto_front"]]
    assert max(errors) > 1e-6


def test_constraint_reports_whether_it_is_active():
    c = Constraint(SAG, 25.0, "<=", "test")
    assert c.report(24.9)["active"] and c.report(24.9)["met"]
    assert not c.report(20.0)["active"] and not c.report(26.0)["met"]
    low = Constraint(SAG, 10.0, ">=")
    np.testing.assert_array_equal(low.violation([9.0, 11.0]), [1.0, -1.0])
    with pytest.raises(ValueError, match="sense"):
        Constraint(SAG, 1.0, "<")


def test_limits_on_one_quantity_and_on_an_objective():
    TR = PaperProblem.objectives[0]

    @dataclass(frozen=True)
    class Banded(SagLimitedProblem):
        @property
        def constraints(self):
            return (
                Constraint(SAG, 25.0, "<="),
                Constraint(SAG, 5.0, ">="),
                Constraint(TR, 3.0, "<="),
            )

    cfg = pl.OptimizerConfig.from_mapping({"problem": "paper"})
    paper = PaperProblem.from_settings(cfg)
    problem = Banded(paper.model, paper.space, 25.0)
    assert problem.output_names == ("tr", "f_hz", "sag_mm")  # each quantity once
    Y = np.array([[1.2, 1.0, 20.0], [1.2, 1.0, 30.0], [3.5, 1.0, 20.0], [1.2, 1.0, 4.0]])
    np.testing.assert_array_equal(
        problem.violations(Y),
        [[-5.0, -15.0, -1.8], [5.0, -25.0, -1.8], [-5.0, -15.0, 0.5], [-21.0, 1.0, -1.8]],
    )
    assert list(problem.feasible(Y)) == [True, False, False, False]
    assert list(problem.front(Y)) == [0]
