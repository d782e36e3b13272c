"""The optimizer's stages one by one (sample, assess, infill, search, verify, decide,
hypervolume, report) on small real runs of the paper problem, and the executors.
"""

from __future__ import annotations

import concurrent.futures
import copy
import time

import numpy as np
import pytest

from seat_optimizer import pipeline as pl
from seat_optimizer import stages as st
from seat_optimizer.blas import single_threaded_blas
from seat_optimizer.cancel import OptimizationCancelled
from seat_optimizer.executors import InProcessExecutor, TrueModelEvaluator, evaluate_designs
from seat_optimizer.fronts import hypervolume, hypervolume_subset, non_dominated, spread_subset
from seat_optimizer.nsga import reference_front
from seat_optimizer.problems import build_problem
from seat_optimizer.space import design_from_dict, design_of
from seat_optimizer.stages.infill import dedupe, infill_pick
from seat_optimizer.stages.report import design_rows
from seat_optimizer.stages.verify import verify_pick
from seat_optimizer.surrogates import AssessPlan
from seat_optimizer.surrogates.trend import WithTrend
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit

SMALL = {
    "problem": "paper",
    "samples": 12,
    "ga_population": 10,
    "ga_generations": 5,
    "bp_epochs": 20,
    "accuracy_seeds": 2,
    "cv_folds": 3,
    "cv_repeats": 1,
    "holdout_samples": 10,
    "nsga_population": 12,
    "nsga_generations": 6,
    "verify_points": 8,
}
GP_INFILL = {**SMALL, "surrogate": "gp", "gp_restarts": 0, "infill_rounds": 2, "infill_points": 3}


def make_ctx(progress=None, cancel=None, **changes) -> st.RunContext:
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, **changes})
    problem = build_problem(cfg)
    return st.RunContext.create(cfg, problem, TrueModelEvaluator(problem, 1), progress, cancel)


def exact(ctx, X) -> np.ndarray:
    """The true model, design by design (as the evaluator runs it)."""
    return np.array([ctx.problem.evaluate(x) for x in np.atleast_2d(X)])


def run_stages(ctx):
    samples = st.sample(ctx)
    assessment = st.assess(ctx, samples)
    grown = st.infill(ctx, assessment.model, samples)
    proposals = st.final_search(ctx, grown.model, grown.nsga_seconds)
    verified = st.verify(ctx, proposals, grown.pool)
    return samples, assessment, grown, proposals, verified


def without_timing(result: dict) -> dict:
    result = copy.deepcopy(result)
    result.pop("timing_s")
    return result


# --------------------------------------------------------------------------- sample


def test_sample_simulates_baseline_lhs_and_an_independent_holdout():
    ctx = make_ctx(seed=5)
    s = st.sample(ctx)
    np.testing.assert_array_equal(s.x_base, design_of(SeatParams()))  # the default seat
    np.testing.assert_array_equal(s.F_base, exact(ctx, s.x_base)[0])
    assert s.X.shape == (12, 4) and s.X_hold.shape == (10, 4)
    U = ctx.problem.space.to_unit(s.X)
    for j in range(4):  # one sample per stratum of every variable
        assert sorted(np.floor(U[:, j] * 12).astype(int)) == list(range(12))
    np.testing.assert_array_equal(s.Y, exact(ctx, s.X))
    np.testing.assert_array_equal(s.Y_hold, exact(ctx, s.X_hold))
    assert not np.isin(s.X_hold, s.X).any()
    assert ctx.counts == {
        "baseline": 1,
        "samples": 12,
        "holdout": 10,
        "infill": 0,
        "verification": 0,
    }
    assert set(ctx.timing) == {"baseline", "sampling", "holdout"}
    again = st.sample(make_ctx(seed=5))
    np.testing.assert_array_equal(again.X, s.X)
    assert not np.array_equal(st.sample(make_ctx(seed=6)).X, s.X)


# --------------------------------------------------------------------------- assess


@pytest.mark.parametrize("surrogate", ["gabp", "gp"])
def test_assess_returns_the_model_fitted_on_the_samples_and_its_accuracy(surrogate):
    ctx = make_ctx(surrogate=surrogate, gp_restarts=0)
    s = st.sample(ctx)
    a = st.assess(ctx, s)
    acc = a.accuracy
    assert set(acc) == {"cv", "holdout", "final_holdout", "train"}
    assert acc["cv"]["runs"] == acc["holdout"]["runs"] == 2
    for name in ("tr", "f_hz"):
        assert set(acc["cv"][name]) == {"r2", "r2_sd", "mae", "mae_sd", "rmse", "rmse_sd"}
    # the optimised model is the one fitted on all samples with the run's seed: the
    # assessment's own training runs never change it
    direct = ctx.fit_surrogate(s.X, s.Y)
    np.testing.assert_array_equal(a.model.predict(s.X_hold), direct.predict(s.X_hold))
    train = np.mean(np.abs(a.model.predict(s.X) - s.Y), axis=0)
    assert acc["train"]["tr"]["mae"] == pytest.approx(train[0])
    plain = st.assess(make_ctx(surrogate=surrogate, gp_restarts=0, accuracy_seeds=0), s)
    assert plain.accuracy["cv"] is None and plain.accuracy["holdout"] is None
    np.testing.assert_array_equal(plain.model.predict(s.X_hold), direct.predict(s.X_hold))


# --------------------------------------------------------------------------- search, infill


def test_search_proposes_the_surrogates_front():
    ctx = make_ctx(surrogate="gp", gp_restarts=0, infill_rounds=1)
    s = st.sample(ctx)
    model = ctx.fit_surrogate(s.X, s.Y)
    p = st.search(ctx, model, 0)
    assert np.all(ctx.problem.space.contains(p.X))
    assert np.all(np.diff(p.F[:, 0]) >= 0)  # sorted by TR
    # NSGA-II ranked the pessimistic side (prediction + 1 sd); P holds the predictions
    mu, sd = model.predict(p.X, return_std=True)
    np.testing.assert_allclose(p.F, model.predict_shifted(p.X, 1.0), rtol=1e-9)
    np.testing.assert_allclose(p.F, mu * np.exp(sd), rtol=1e-9)  # GP of log TR, log f
    np.testing.assert_allclose(p.P, mu, rtol=1e-12)
    np.testing.assert_allclose(p.SD, sd, rtol=1e-12)
    assert len(non_dominated(p.F)) == len(p.F)
    plain = st.search(make_ctx(surrogate="gp", gp_restarts=0, surrogate_sd_penalty=0.0), model, 0)
    np.testing.assert_allclose(plain.F, model.predict(plain.X), rtol=1e-9)
    np.testing.assert_array_equal(st.search(ctx, model, 0).X, p.X)  # the run's seed
    assert not np.array_equal(st.search(ctx, model, 1).X, p.X)


def test_a_search_started_from_simulated_front_designs_keeps_what_they_reach():
    ctx = make_ctx(
        surrogate="gp",
        gp_restarts=0,
        nsga_start="front",
        nsga_generations=3,
        surrogate_sd_penalty=0,
    )
    s = st.sample(ctx)
    model = ctx.fit_surrogate(s.X, s.Y)
    start = st.start_designs(ctx, s.X, s.Y)
    # the LHS samples on the feasible non-dominated front (the paper problem: no limits)
    front = ctx.problem.front(s.Y)
    assert 0 < len(start) <= ctx.config.nsga_population // 2
    assert all(any(np.array_equal(x, y) for y in s.X[front]) for x in start)
    p = st.search(ctx, model, 0, start=start)
    # NSGA-II is elitist (a front smaller than the population survives whole): its front is
    # at least as good as every design it started from
    F0 = model.predict(start)[:, :2]
    assert all(np.any(np.all(f + 1e-12 >= p.F, axis=1)) for f in F0)
    assert st.start_designs(make_ctx(nsga_start="random"), s.X, s.Y) is None


def test_verify_picks_the_rule_s_design_then_those_adding_the_most_hypervolume_to_the_pool():
    ctx = make_ctx(verify_selection="hypervolume", verify_points=4)
    t = np.linspace(0.05, 0.95, 30)
    F = np.c_[t, (1.0 - np.sqrt(t)) ** 2 + 0.05]
    prop = st.Proposals(np.zeros((30, 4)), F, F, 0.0)
    pool = st.Pool()
    pool.add(np.zeros((2, 4)), F[[3, 20]], F[[3, 20]] + [0.0, 0.01], "infill 1")
    ctx.baseline_objectives = np.array([1.0, 1.0])
    pick = verify_pick(ctx, prop, pool)
    first = ctx.select(F)
    base = np.vstack([F[[3, 20]] + [0.0, 0.01], F[[first]]])
    rest = hypervolume_subset(F, 3, [1.0, 1.0], base)
    np.testing.assert_array_equal(pick, np.sort(np.r_[first, rest]))
    assert first not in rest
    assert 3 not in pick or 20 not in pick  # the pool's designs are already there
    # the improve rule's design (the lowest first objective within the base seat's second)
    # adds a sliver of hypervolume at the box's edge, yet is always verified
    imp = make_ctx(verify_selection="hypervolume", verify_points=4, decision="improve")
    imp.baseline_objectives = np.array([1.0, F[25, 1] + 1e-9])
    assert imp.select(F) == 25 and 25 not in hypervolume_subset(F, 4, imp.baseline_objectives)
    assert 25 in verify_pick(imp, prop, st.Pool())
    # no reference point (the base seat not evaluable), or spread chosen: evenly spread
    for c in (make_ctx(verify_selection="spread", verify_points=4), ctx):
        if c is ctx:
            c.baseline_objectives = None
        np.testing.assert_array_equal(verify_pick(c, prop, pool), spread_subset(F, 4))
    # more designs than add any: the rest evenly spread
    ctx.baseline_objectives = np.array([0.5, 1.0])
    pick = verify_pick(ctx, prop, pool)
    assert len(pick) == 4 == len(set(pick.tolist()))


def test_the_improving_region_searches_and_simulates_only_designs_predicted_to_improve():
    comfort = {
        "problem": "comfort",
        "comfort_evaluation": "linearised",
        "input_duration_s": 60.0,
        "surrogate": "gp",
        "gp_restarts": 0,
        "samples": 20,
        "infill_rounds": 1,
        "nsga_population": 20,
        "nsga_generations": 40,
    }
    ctx = make_ctx(**comfort, front_region="improving", nsga_final_population=40)
    s = st.sample(ctx)
    model = ctx.fit_surrogate(s.X, s.Y)
    base = ctx.baseline_objectives
    whole = st.search(make_ctx(**comfort, front_region="whole"), model, 0)
    capped = st.search(ctx, model, 0)
    # the whole predicted front reaches beyond the base seat; NSGA-II with the caps does not
    assert np.any(np.any(base < whole.F, axis=1)) and len(capped.X) >= 5
    assert np.all(base >= capped.F) and len(capped.X) <= 20
    # the last run (the verification's) has the larger population, capped the same way
    final = st.search(ctx, model, ctx.n_runs - 1)
    assert np.all(base >= final.F) and 20 < len(final.X) <= 40
    # infill and verification spread over the rows predicted to improve
    parts = ((whole.X, capped.X), (whole.F, capped.F), (whole.P, capped.P))
    both = st.Proposals(*(np.vstack(p) for p in parts), 0.0)
    inside = ctx.simulated_region(both.P)
    np.testing.assert_array_equal(inside, np.flatnonzero(np.all(both.P[:, :2] < base, axis=1)))
    assert 0 < len(inside) < len(both.P)
    pick = infill_pick(ctx, model, both)
    assert set(pick) <= set(inside) and len(pick) == min(ctx.config.infill_points, len(inside))
    v = st.verify(ctx, both, st.Pool())
    assert len(v.X) and all(any(np.array_equal(x, y) for y in both.X[inside]) for x in v.X)
    # nothing predicted to improve on impossible caps: the whole front, as without caps
    ctx.baseline_objectives = 0.1 * whole.F.min(axis=0)
    np.testing.assert_array_equal(st.search(ctx, model, 0).X, whole.X)
    assert len(ctx.simulated_region(whole.P)) == len(whole.P)


def test_infill_adds_simulated_proposals_with_the_proposing_models_predictions():
    ctx = make_ctx(**GP_INFILL)
    s = st.sample(ctx)
    a = st.assess(ctx, s)
    g = st.infill(ctx, a.model, s)
    assert [r["round"] for r in g.log] == [1, 2]
    added = [r["added"] for r in g.log]
    assert len(g.X_train) == 12 + sum(added) == 12 + ctx.counts["infill"]
    assert g.pool.source == ["infill 1"] * added[0] + ["infill 2"] * added[1]
    X1, P1, F1 = g.pool.X[0], g.pool.P[0], g.pool.F[0]
    np.testing.assert_array_equal(F1, exact(ctx, X1))
    np.testing.assert_allclose(P1, a.model.predict(X1), rtol=1e-9)  # round 1: the first model
    err = 100 * np.abs(P1 - F1) / F1
    assert g.log[0]["mean_relative_error_pct"]["tr"] == pytest.approx(err[:, 0].mean())
    np.testing.assert_array_equal(g.X_train[:12], s.X)
    refit = ctx.fit_surrogate(g.X_train, g.Y_train, 2)
    np.testing.assert_array_equal(g.model.predict(s.X_hold), refit.predict(s.X_hold))
    none = st.infill(make_ctx(**{**GP_INFILL, "infill_rounds": 0}), a.model, s)
    assert none.model is a.model and len(none.pool) == 0 and none.log == []


def test_dedupe_drops_designs_already_simulated():
    space = build_problem(pl.OptimizerConfig.preset("paper")).space
    old = np.array([[30.0, 5.0, 20.0, 1.0]])
    new = np.array([[30.0, 5.0, 20.0, 1.0], [40.0, 5.0, 20.0, 1.0], [40.0, 5.0, 20.0, 1.0]])
    assert list(dedupe(new, old, space)) == [1]


# --------------------------------------------------------------------------- verify, decide


def test_verify_simulates_a_spread_of_the_front_and_joins_the_pool():
    ctx = make_ctx(**GP_INFILL)
    _s, _a, g, p, v = run_stages(ctx)
    n_prev = len(g.pool)
    assert v.n_prev == n_prev and len(v.X) == n_prev + ctx.counts["verification"]
    assert ctx.counts["verification"] == min(8, len(p.X))
    np.testing.assert_array_equal(v.F, exact(ctx, v.X))
    np.testing.assert_array_equal(v.F_final, v.F[n_prev:])
    assert v.source[n_prev:] == ["verification"] * (len(v.X) - n_prev)
    assert v.chosen is None
    # the predicted front's choice is always simulated too
    ctx2 = make_ctx(**{**GP_INFILL, "decide_on": "predicted", "verify_points": 2})
    v2 = run_stages(ctx2)[-1]
    assert v2.chosen is not None and v2.chosen >= v2.n_prev


def _verified(F, n_prev):
    F = np.asarray(F, float)
    X = np.column_stack(
        [np.linspace(20, 90, len(F)), np.full(len(F), 5.0), np.full(len(F), 30.0), np.ones(len(F))]
    )
    return st.Verified(
        X,
        F * 1.01,
        F,
        ["infill 1"] * n_prev + ["verification"] * (len(F) - n_prev),
        n_prev,
        F[n_prev:],
        None,
    )


def _samples(F_base, Y):
    Y = np.asarray(Y, float)
    X = np.tile([30.0, 5.0, 20.0, 1.0], (len(Y), 1))
    return st.Samples(
        np.array([45.0, 5.0, 30.0, 1.0]), np.asarray(F_base, float), X, Y, X[:0], Y[:0]
    )


def test_decide_picks_on_the_verified_front_among_the_final_verification():
    ctx = make_ctx()
    # rows 0-1 from infill, 2-5 from the final verification; row 3 is dominated
    F = [[1.0, 3.0], [3.0, 1.0], [1.5, 2.0], [2.5, 2.5], [2.0, 1.5], [1.2, 2.6]]
    d = st.decide(ctx, _samples([4.0, 4.0], [[3.0, 3.0], [2.0, 3.5]]), _verified(F, 2))
    assert list(d.front) == [0, 5, 2, 4, 1]
    assert d.index in (2, 4, 5)  # a final-verification design on the front
    sel = d.selected
    assert sel["simulated"] == {"tr": F[d.index][0], "f_hz": F[d.index][1]}
    assert sel["relative_error_pct"]["tr"] == pytest.approx(1.0)
    assert sel["source"] == "verification" and sel["on_verified_front"]
    red = d.baseline["reduction_pct"]["vs_baseline"]
    assert red["tr"] == pytest.approx(100 * (4.0 - F[d.index][0]) / 4.0)
    assert d.baseline["best_sample"]["tr"] in (3.0, 2.0)
    # no final-verification design on the front: the whole front
    d2 = st.decide(ctx, _samples([4.0, 4.0], [[3.0, 3.0]]), _verified([[1.0, 1.0], [2.0, 2.0]], 1))
    assert list(d2.front) == [0] and d2.index == 0 and d2.selected["source"] == "infill 1"
    # nothing usable: no selection
    d3 = st.decide(ctx, _samples([4.0, 4.0], [[3.0, 3.0]]), _verified([[np.nan, 1.0]], 0))
    assert d3.index == -1 and d3.selected is None and "reduction_pct" not in d3.baseline


# --------------------------------------------------------------------------- hypervolume


def test_hypervolume_is_normalised_by_the_base_seat():
    ctx = make_ctx()
    samples = _samples([2.0, 4.0], [[1.5, 3.0]])
    verified = _verified([[1.0, 2.0], [1.8, 3.9]], 0)
    grown = st.InfillResult(None, samples.X, samples.Y, st.Pool(), [], 0.0)
    decision = st.decide(ctx, samples, verified)
    hv = st.hypervolume_report(ctx, samples, grown, verified, decision)
    # (1, 2) / (2, 4) = (0.5, 0.5) dominates a quarter of the unit box ((1.8, 3.9) is dominated)
    assert list(decision.front) == [0]
    assert hv["verified"] == pytest.approx(0.25, rel=1e-12)
    assert hv["reference_point"] == {"tr": 2.0, "f_hz": 4.0}
    assert hv["normalization"].startswith("objectives divided by the base seat's (TR, f)")
    assert hv["all_simulated"] == pytest.approx(hv["verified"])
    assert "ratio" not in hv and ctx.timing["reference"] < 1.0


def test_hypervolume_against_the_reference_front():
    ctx = make_ctx(
        **GP_INFILL, reference_front=True, reference_population=40, reference_generations=40
    )
    s, _a, g, _p, v = run_stages(ctx)
    hv = st.hypervolume_report(ctx, s, g, v, st.decide(ctx, s, v))
    assert hv["reference_points"] > 1 and hv["reference_evaluations"] == 1600
    assert hv["ratio"] == pytest.approx(hv["verified"] / hv["reference"])
    assert 0 <= hv["ratio"] <= 1.0  # 0: no verified design dominates the base seat
    # the stricter variant: normalised by the reference front's own ideal and nadir
    _, F_ref, _ = reference_front(ctx.config)
    lo, hi = F_ref.min(axis=0), F_ref.max(axis=0)
    rp = hi + 0.1 * (hi - lo)
    front = st.decide(ctx, s, v).front
    fn = hv["front_normalized"]
    assert fn["verified"] == hypervolume(v.F[front], rp, lo, hi)
    assert fn["ratio"] == pytest.approx(fn["verified"] / hypervolume(F_ref, rp, lo, hi))


# --------------------------------------------------------------------------- report


def test_report_of_the_stages_is_the_pipelines_result():
    ctx = make_ctx(**GP_INFILL, seed=2)
    with single_threaded_blas():  # as run_optimization
        s, a, g, p, v = run_stages(ctx)
    d = st.decide(ctx, s, v)
    hv = st.hypervolume_report(ctx, s, g, v, d)
    ctx.timing["total"] = 0.0
    res = st.report(ctx, s, a, g, p, v, d, hv)
    assert without_timing(res) == without_timing(pl.run_optimization(ctx.config))
    assert res["true_simulations"]["parallel"] == "serial"
    assert res["true_simulations"]["optimization_total"] == 12 + ctx.counts["infill"] + len(
        v.F_final
    )
    row = res["pareto_front"][0]
    x = design_from_dict(row)
    assert (row["tr"], row["f_hz"]) == tuple(exact(ctx, x)[0])
    assert "constraints" not in res


def test_design_rows_carry_predictions_and_errors():
    rows = design_rows(
        ("tr", "f_hz"),
        np.array([[30.0, 5.0, 20.0, 1.0]]),
        np.array([[2.0, 1.0]]),
        np.array([[2.2, 1.0]]),
    )
    assert rows == [
        {
            "K1_N_per_mm": 30.0,
            "C1_Ns_per_mm": 5.0,
            "K2_N_per_mm": 20.0,
            "C2_Ns_per_mm": 1.0,
            "tr": 2.0,
            "f_hz": 1.0,
            "tr_predicted": 2.2,
            "f_hz_predicted": 1.0,
            "tr_error_pct": pytest.approx(10.0),
            "f_hz_error_pct": 0.0,
        }
    ]


# --------------------------------------------------------------------------- executors


def test_any_executor_gives_the_same_result():
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, "seed": 4, "accuracy_seeds": 0})
    ref = pl.run_optimization(cfg)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        res = pl.run_optimization(cfg, executor=pool)
    assert res["true_simulations"]["parallel"] == "executor ThreadPoolExecutor"
    res["true_simulations"]["parallel"] = ref["true_simulations"]["parallel"]
    assert without_timing(res) == without_timing(ref)


class _TaskFuture:
    """A future with only done/result/cancel (as a Dask Future has), not a
    concurrent.futures.Future.
    """

    def __init__(self, inner):
        self._inner = inner

    def done(self):
        return self._inner.done()

    def result(self):
        return self._inner.result()

    def cancel(self):
        return self._inner.cancel()


class _TaskClient:
    """Something with `submit` whose futures are not concurrent.futures ones."""

    def __init__(self, pool):
        self.pool = pool

    def submit(self, fn, *args):
        return _TaskFuture(self.pool.submit(fn, *args))


def test_a_client_with_its_own_futures_runs_the_evaluations():
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, "seed": 4, "accuracy_seeds": 0})
    ref = pl.run_optimization(cfg)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        res = pl.run_optimization(cfg, executor=_TaskClient(pool))
    assert res["true_simulations"]["parallel"] == "executor _TaskClient"
    assert res["pareto_front"] == ref["pareto_front"] and res["selected"] == ref["selected"]


def test_evaluate_designs_polls_cancel_between_designs():
    X = np.arange(10.0)[:, None]
    out = np.empty((10, 1))
    seen = []
    stop = {"after": 4}
    with pytest.raises(OptimizationCancelled) as err:
        evaluate_designs(
            InProcessExecutor(),
            lambda x: seen.append(x[0]) or [2 * x[0]],
            X,
            out,
            cancel=lambda: len(seen) >= stop["after"],
            stage="sampling",
        )
    assert (err.value.stage, err.value.generation) == ("sampling", 4) and seen == [0, 1, 2, 3]
    progress = []
    assert (
        evaluate_designs(
            InProcessExecutor(),
            lambda x: [2 * x[0]],
            X,
            out,
            progress=lambda i, n: progress.append((i, n)),
        )
        == 10
    )
    np.testing.assert_array_equal(out[:, 0], 2 * X[:, 0])
    assert progress[-1] == (10, 10)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        out2 = np.empty((10, 1))
        evaluate_designs(pool, lambda x: [2 * x[0]], X, out2)
    np.testing.assert_array_equal(out2, out)


def test_in_process_executor_keeps_the_exception():
    fut = InProcessExecutor().submit(lambda: 1 / 0)
    assert isinstance(fut.exception(), ZeroDivisionError)
    assert list(InProcessExecutor().map(lambda v: v + 1, [1, 2])) == [2, 3]


def test_cancel_stops_a_pool_and_drops_what_has_not_started():
    started = []

    def slow(x):
        started.append(x[0])
        time.sleep(0.05)
        return [x[0]]

    X = np.arange(40.0)[:, None]
    with (
        concurrent.futures.ThreadPoolExecutor(2) as pool,
        pytest.raises(OptimizationCancelled) as err,
    ):
        evaluate_designs(pool, slow, X, np.empty((40, 1)), cancel=lambda: len(started) >= 4)
    assert 2 <= err.value.generation < 40
    assert len(started) < 10  # the queued designs were cancelled, not run


# --------------------------------------------------------------------------- trend


class _Ratio:
    """A stand-in surrogate: predicts the mean of what it was fitted on (log outputs
    optional, a constant sd).
    """

    has_std = True

    def __init__(self, log_outputs):
        self.log_outputs = np.asarray(log_outputs, bool)

    def fit(self, X, Y, progress=None, cancel=None):
        self.Y = np.asarray(Y, float)
        return self

    def predict(self, X, return_std=False):
        mu = np.tile(self.Y.mean(axis=0), (len(np.atleast_2d(X)), 1))
        return (mu, np.full_like(mu, 0.1)) if return_std else mu

    def fitted_info(self):
        return {}


def test_a_trended_surrogate_learns_ratios_and_predicts_trend_times_ratio():
    X = np.arange(8.0).reshape(4, 2) + 1.0
    Y = np.column_stack([2.0 * X[:, 0], 3.0 * X[:, 1], X.sum(axis=1)])
    calls = []

    def trend(Xq):
        calls.append(len(Xq))
        return np.atleast_2d(Xq)[:, [0, 1]]  # outputs 0 and 1: trend x 2 and x 3

    inner = _Ratio([True, False, False])
    model = WithTrend(inner, trend, [0, 1]).fit(X, Y)
    np.testing.assert_allclose(inner.Y[:, :2], [[2.0, 3.0]] * 4)  # it saw the ratios
    Xq = np.array([[10.0, 20.0], [0.5, 7.0]])
    mu, sd = model.predict(Xq, return_std=True)
    np.testing.assert_allclose(mu[:, :2], [[20.0, 60.0], [1.0, 21.0]])
    np.testing.assert_allclose(mu[:, 2], Y[:, 2].mean())  # untrended column as fitted
    # a log output's sd is relative (unchanged), a plain one scales with the trend
    np.testing.assert_allclose(sd, [[0.1, 2.0, 0.1], [0.1, 0.7, 0.1]])
    n = len(calls)
    model.predict(Xq)  # the same batch again (the pessimistic NSGA-II): the trend kept
    assert len(calls) == n


def test_assessment_of_a_trended_model_is_in_the_outputs_units():
    Y = np.array([[1.0, 4.0], [2.0, 5.0]])
    S = np.array([[10.0, 1.0], [20.0, 1.0]])
    plan = AssessPlan(0, 2, 1, np.random.default_rng(0), Y, Y, ["a", "b"], S, S)
    got = plan.metrics(Y, Y + 0.5)
    assert got["a"]["mae"] == pytest.approx(0.5 * 15.0) and got["b"]["mae"] == pytest.approx(0.5)


def test_the_paper_pipeline_models_the_comfort_problems_trend_ratios_only_in_the_time_domain():
    base = {"problem": "comfort", "input": "EM3", "input_duration_s": 60.0, "pipeline": "paper"}
    cfg = pl.OptimizerConfig.from_mapping(base)
    problem = build_problem(cfg)
    ctx = st.RunContext.create(cfg, problem, TrueModelEvaluator(problem, 1))
    names = [problem.output_names[j] for j in ctx.modelled]
    assert [names[c] for c in ctx.trend_columns] == list(problem.trend)
    for changes in ({"comfort_evaluation": "linearised"}, {"surrogate_trend": "none"}):
        cfg = pl.OptimizerConfig.from_mapping({**base, **changes})
        problem = build_problem(cfg)
        ctx = st.RunContext.create(cfg, problem, TrueModelEvaluator(problem, 1))
        assert not len(ctx.trend_columns)
    assert not len(make_ctx(surrogate_trend="physical").trend_columns)  # paper problem: none
