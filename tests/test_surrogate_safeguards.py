"""The GA-BP surrogate's safeguards against exploitation (log inputs and outputs, bounded
output layer, weight decay and early stopping chosen by CV, an ensemble whose spread NSGA-II
sees), the pessimistic NSGA-II objective, and the result's R^2 table and WARNs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
import pytest
import torch
from tensors import assert_close

from seat_optimizer import pipeline as pl
from seat_optimizer.nsga import SurrogateProblem
from seat_optimizer.problems import seat_model as sm
from seat_optimizer.problems.base import Constraint, Problem, Quantity
from seat_optimizer.space import DesignSpace
from seat_optimizer.stages.report import judge
from seat_optimizer.surrogates import gabp
from seat_optimizer.surrogates import gabp_surrogate as gs
from seat_optimizer.surrogates.base import Surrogate

pytestmark = pytest.mark.unit

FAST = {"ga_generations": 15, "bp_epochs": 150, "gabp_ensemble": 3, "gabp_selection_folds": 3}
SPACE = DesignSpace()


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def paper_samples():
    X = SPACE.latin_hypercube(30, np.random.default_rng(4))
    return X, sm.SeatObjectives().evaluate_batch_exact(X)


def _surrogate(X, Y, seed=3, **changes):
    cfg = pl.OptimizerConfig.from_mapping({**FAST, **changes})
    return gs.GABPSurrogate.create(cfg, (SPACE.xl, SPACE.xu), seed).fit(X, Y)


def test_bounded_output_and_weight_decay_gradients_are_autograds():
    rng = np.random.default_rng(0)
    X = torch.as_tensor(rng.uniform(-1, 1, (20, 4)))
    Y = torch.as_tensor(rng.uniform(-1, 1, (3, 20, 2)))
    w = torch.randn((3, 37), dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    w = 3 * w  # large weights: the bounded layer saturates
    mask = torch.ones(3, 20, dtype=torch.float64)
    mask[1, :6] = 0.0
    decay = torch.tensor([0.0, 1e-2, 0.3], dtype=torch.float64)
    val = 1.0 - mask
    batch = gabp.TrainingBatch(X, Y, mask, 5, True, decay)
    loss, grad, v = gabp.loss_and_gradient(w, batch, val)
    wa = w.clone().requires_grad_(True)
    la = gabp.batched_mse(wa[:, None, :], batch)[:, 0]
    la.sum().backward()
    assert_close(loss, la.detach())
    assert_close(grad, wa.grad)
    # the validation MSE is the plain MSE on the held-out samples
    out = gabp.forward_single(w[1], X, 5, 2, True)
    keep = val[1] > 0
    assert_close(v[1], ((out[keep] - Y[1][keep]) ** 2).mean())
    # and the bounded layer bounds every output
    big = gabp.batched_forward(100 * w[:, None, :], X, 5, 2, True)
    assert float(big.abs().max()) <= gabp.OUTPUT_BOUND


def test_predictions_are_positive_and_within_the_widened_training_range(paper_samples):
    X, Y = paper_samples
    model = _surrogate(X, Y)
    assert model.log_outputs.tolist() == [True, True]
    U = np.random.default_rng(9).uniform(size=(20000, 4))
    Xq = SPACE.xl + U * (SPACE.xu - SPACE.xl)
    Xq = np.vstack([Xq, SPACE.xl, SPACE.xu])  # corners too
    P = model.predict(Xq)
    assert np.all(np.isfinite(P)) and np.all(P > 0)
    lo, hi = np.log(Y).min(axis=0), np.log(Y).max(axis=0)
    widen = (gabp.OUTPUT_BOUND - 1) / 2 * (hi - lo)
    assert np.all(np.log(P) >= lo - widen - 1e-9) and np.all(np.log(P) <= hi + widen + 1e-9)
    # the paper's network as published (linear inputs and outputs, linear layer) has no
    # such bound: its output grows without limit with its pre-activation
    lin = gabp.batched_forward(torch.full((1, 1, 37), 50.0), torch.ones(1, 4), 5)
    assert float(lin.max()) > 100 * gabp.OUTPUT_BOUND


def test_a_non_positive_output_is_modelled_as_it_is(paper_samples):
    X, Y = paper_samples
    Y2 = np.column_stack([Y[:, 0], Y[:, 1] - 2.0])  # negative values in the second output
    model = _surrogate(X, Y2, gabp_ensemble=2)
    assert model.log_outputs.tolist() == [True, False]
    assert np.all(model.predict(X)[:, 0] > 0)
    assert np.any(model.predict(X)[:, 1] < 0)


def test_regularisation_is_the_lowest_mean_validation_error(paper_samples):
    X, Y = paper_samples
    st = gabp.GABPSettings(**{**FAST, "gabp_weight_decays": "0,0.1"})
    Z = np.log(Y)
    reg = gs.select_regularisation(X, Z, (SPACE.xl, SPACE.xu), st, seed=2)
    assert reg.folds == 3 and reg.candidates == (0.0, 0.1)
    assert reg.decay in reg.candidates and 0 <= reg.epochs <= st.bp_epochs
    assert reg.cv_mse[reg.candidates.index(reg.decay)] == min(reg.cv_mse)
    # the same partition and networks, trained here, give the recorded validation curve
    test = gs.kfold_masks(30, 3, 1, np.random.default_rng(2 + gs.SELECTION_SEED_OFFSET))[0]
    nets = gabp.train_gabp(
        X,
        Z,
        (SPACE.xl, SPACE.xu),
        st,
        2 + gs.SELECTION_SEED_OFFSET,
        np.tile((~test).astype(float), (2, 1)),
        decay=np.repeat([0.0, 0.1], 3),
        val_masks=np.tile(test.astype(float), (2, 1)),
    )
    mean_val = nets.val_history.reshape(2, 3, -1).mean(axis=1)
    assert min(reg.cv_mse) == pytest.approx(mean_val.min(), rel=1e-12)
    assert mean_val[reg.candidates.index(reg.decay), reg.epochs] == pytest.approx(min(reg.cv_mse))
    # switched off: the first candidate and every epoch (the paper's training)
    off = gs.select_regularisation(
        X, Z, (SPACE.xl, SPACE.xu), gabp.GABPSettings(**{**FAST, "gabp_selection_folds": 0}), 2
    )
    assert (off.decay, off.epochs, off.folds) == (0.0, FAST["bp_epochs"], 0)


def test_ensemble_spread_is_the_predictive_sd(paper_samples):
    X, Y = paper_samples
    model = _surrogate(X, Y)
    Xq = X[:7] * 0.97
    Zs = model.networks.predict_all(Xq)
    assert Zs.shape == (3, 7, 2)
    mu, sd = model.predict(Xq, return_std=True)
    np.testing.assert_allclose(mu, np.exp(Zs.mean(axis=0)), rtol=1e-12)
    np.testing.assert_allclose(sd, Zs.std(axis=0, ddof=1), rtol=1e-12)
    assert np.all(sd > 0)
    np.testing.assert_allclose(model.predict_shifted(Xq, 2.0), mu * np.exp(2 * sd), rtol=1e-12)
    info = model.fitted_info()
    assert info["ensemble"] == 3 and info["chosen_by"] == "3-fold cross-validation"
    one = _surrogate(X, Y, gabp_ensemble=1)
    assert not one.has_std
    with pytest.raises(ValueError, match="no predictive sd"):
        one.predict(Xq, return_std=True)
    # NSGA-II then ranks on the predictions themselves
    out: dict = {}
    SurrogateProblem(
        pl.build_problem(pl.OptimizerConfig.from_mapping({"problem": "paper"})), one, 1.0
    )._evaluate(Xq, out)
    np.testing.assert_allclose(out["F"], one.predict(Xq))


SAG = Quantity("q", "1", "q", "a constrained quantity")
FLOOR = Quantity("r", "1", "r", "a quantity with a lower limit")


@dataclass(frozen=True)
class _Limited(Problem):
    name: ClassVar[str] = "limited"
    objectives: ClassVar[tuple] = (Quantity("a", "1", "a", "a"), Quantity("b", "1", "b", "b"))
    constraints: ClassVar[tuple] = (Constraint(SAG, 2.0, "<="), Constraint(FLOOR, 1.0, ">="))
    space: DesignSpace = field(default_factory=DesignSpace)

    @classmethod
    def from_settings(cls, settings):
        return cls()

    def evaluate(self, x):
        raise NotImplementedError

    def baseline_design(self):
        return self.space.xl


class _Known(Surrogate):
    """Predictions mu = (1, 2, 3, 4) per design, sd = (0.1, 0.2, 0.3, 0.4); outputs 0 and 2
    modelled in log units.
    """

    name = "known"
    has_std = True
    log_outputs = np.array([True, False, True, False])

    @classmethod
    def create(cls, settings, bounds, seed):
        return cls()

    def fit(self, X, Y, progress=None, cancel=None):
        return self

    def predict(self, X, return_std=False):
        mu = np.tile([1.0, 2.0, 3.0, 4.0], (len(X), 1))
        return (mu, np.tile([0.1, 0.2, 0.3, 0.4], (len(X), 1))) if return_std else mu


def test_nsga2_sees_the_pessimistic_side_of_each_objective_and_limit():
    X = np.tile(SPACE.xl, (2, 1))
    out: dict = {}
    SurrogateProblem(_Limited(), _Known(), 2.0)._evaluate(X, out)
    np.testing.assert_allclose(out["F"], [[math.exp(0.2), 2.4]] * 2)
    # q <= 2 at q + 2 sd (log units: 3 exp(0.6)); r >= 1 at r - 2 sd (4 - 0.8)
    np.testing.assert_allclose(out["G"], [[3 * math.exp(0.6) - 2.0, 1.0 - 3.2]] * 2)
    plain: dict = {}
    SurrogateProblem(_Limited(), _Known(), 0.0)._evaluate(X, plain)
    np.testing.assert_allclose(plain["F"], [[1.0, 2.0]] * 2)
    np.testing.assert_allclose(plain["G"], [[1.0, -3.0]] * 2)


def test_judge_names_each_doubt():
    ctx = SimpleNamespace(problem=SimpleNamespace(output_names=("tr", "f_hz"), n_obj=2))

    def row(train, cv, hold, model):
        return {"train": train, "cv": cv, "holdout": hold, "model_holdout": model}

    sur = {"r2": {"tr": row(0.99, -1.0, 0.2, 0.3), "f_hz": row(0.99, 0.9, 0.9, 0.95)}}
    sel = {"relative_error_pct": {"tr": 1.0, "f_hz": 12.5}}
    w = judge(ctx, sur, sel, np.array([[1.1, 0.9], [-0.2, 0.8]]), 2, [True, True])
    assert len(w) == 4
    assert "hold-out R^2 of tr is 0.30 (train 0.99)" in w[0]
    assert "predicted f_hz is 12.5 % off" in w[1]
    assert "1 designs with tr <= 0 predicted" in w[2]
    assert "only 2 verified" in w[3]
    good = {"r2": {"tr": row(0.99, 0.9, 0.9, 0.9), "f_hz": row(0.99, 0.9, 0.9, 0.9)}}
    ok = {"relative_error_pct": {"tr": 1.0, "f_hz": 2.0}}
    assert judge(ctx, good, ok, np.array([[1.1, 0.9]]), 12, [True, True]) == []
    # a signed output (some training samples <= 0) may be predicted <= 0
    assert judge(ctx, good, ok, np.array([[-1.1, 0.9]]), 12, [False, True]) == []


@pytest.mark.slow  # a whole fit: kept out of `make test-fast`
def test_result_puts_out_of_sample_r2_next_to_train_r2():
    small = {
        "pipeline": "paper",  # GA-BP on the comfort problem
        "samples": 14,
        **FAST,
        "ga_population": 10,
        "accuracy_seeds": 2,
        "cv_folds": 3,
        "cv_repeats": 1,
        "holdout_samples": 12,
        "nsga_population": 12,
        "nsga_generations": 6,
        "verify_points": 8,
    }
    res = pl.run_optimization(pl.OptimizerConfig.from_mapping(small))
    sur = res["surrogate"]
    for name in ("tr", "f_hz"):
        r2 = sur["r2"][name]
        assert r2["train"] == sur["train"][name]["r2"]
        assert r2["cv"] == sur["cv"][name]["r2"]
        assert r2["holdout"] == sur["holdout"][name]["r2"]
        assert r2["model_holdout"] == sur["initial_model_holdout"][name]["r2"]
    assert sur["fitted"]["ensemble"] == 3 and "weight_decay" in sur["fitted"]
    # in the time domain GA-BP models the ratios to the linearisation (its figures are of
    # the outputs, test_optimizer_stages)
    assert sur["trend"] == ["seat", "travel_mm", "tr", "travel_peak_mm", "f_hz"]
    assert res["status"] == ("WARN" if res["warnings"] else "OK")
    for row in res["predicted_front"]:
        assert row["tr"] > 0 and row["f_hz"] > 0 and row["tr_sd"] >= 0


def test_bad_gabp_settings_are_refused_with_a_reason():
    # checked when GA-BP runs (the paper pipeline's surrogate; the default is the GP)
    with pytest.raises(ValueError, match="gabp_weight_decays must be comma-separated"):
        pl.OptimizerConfig(surrogate="gabp", gabp_weight_decays="0,big")
    with pytest.raises(ValueError, match="at least one value"):
        pl.OptimizerConfig(problem="paper", gabp_weight_decays="")
    with pytest.raises(ValueError, match="a value of gabp_weight_decays"):
        pl.OptimizerConfig(pipeline="paper", gabp_weight_decays="0,-1")
    with pytest.raises(ValueError, match="gabp_ensemble"):
        pl.OptimizerConfig(gabp_ensemble=0)
