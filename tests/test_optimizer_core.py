"""seat_optimizer core (no ROS): design space, true-model objectives, GA-BP, GP, metrics,
NSGA-II, decision rules, the settings table, the pipeline's determinism, cancellation and
refusals. The stages one by one: test_optimizer_stages.py.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from pymoo.indicators.hv import Hypervolume
from tensors import assert_close

from seat_analysis import analysis
from seat_optimizer import config, fronts, nsga, presets, settings
from seat_optimizer import pipeline as pl
from seat_optimizer import space as space_
from seat_optimizer.executors import TrueModelEvaluator
from seat_optimizer.problems import seat_model as sm
from seat_optimizer.problems.paper import PaperProblem
from seat_optimizer.surrogates import gabp
from seat_optimizer.surrogates import gp as gpm
from seat_optimizer.surrogates import metrics as mt
from seat_sim import excitations, model
from seat_sim.params import SeatParams

TABLES = json.loads(
    (
        Path(__file__).resolve().parents[1] / "ros_ws/src/seat_sim/config/paper_tables.json"
    ).read_text()
)  # a copy of ../shared/paper/tables.json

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


@pytest.fixture(autouse=True, scope="module")
def _torch_threads_as_the_pipeline():
    """The surrogate called directly runs with the pipeline's torch_threads (default 1), not
    torch's default of one thread per core (slower on a loaded machine).
    """
    before = torch.get_num_threads()
    torch.set_num_threads(pl.OptimizerConfig().torch_threads)
    yield
    torch.set_num_threads(before)


def _without_timing(res: dict) -> dict:
    res = copy.deepcopy(res)
    res.pop("timing_s")
    res["hypervolume"].pop("reference_compute_s", None)
    return res


@pytest.fixture(scope="module")
def paper_run():
    """One run of the paper's configuration (preset `paper`) on the linear model."""
    return pl.run_optimization(pl.OptimizerConfig.preset("paper"))


# --------------------------------------------------------------------------- problem


def test_lhs_sampling_in_bounds_and_stratified():
    space = space_.DesignSpace()
    X = space.latin_hypercube(30, np.random.default_rng(3))
    assert X.shape == (30, 4)
    assert np.all(space.contains(X))
    U = space.to_unit(X)
    for j in range(4):  # one sample per stratum of every variable
        assert sorted(np.floor(U[:, j] * 30).astype(int)) == list(range(30))
    assert space.lower == (20.0, 1.0, 10.0, 0.1) and space.upper == (90.0, 15.0, 50.0, 3.0)


def test_units_round_trip_and_seat():
    x = np.array([45.74, 4.83, 36.73, 1.16])
    p = space_.seat_with(SeatParams(), x)
    assert pytest.approx((45740.0, 4830.0, 36730.0, 1160.0)) == (p.K1, p.C1, p.K2, p.C2)
    np.testing.assert_allclose(space_.design_of(p), x)
    assert space_.design_dict(x)["C1_Ns_per_mm"] == 4.83


@pytest.mark.parametrize("friction", ["none", "equivalent"])
def test_exact_batch_equals_model_resonance(friction):
    space = space_.DesignSpace()
    X = space.latin_hypercube(60, np.random.default_rng(1))
    obj = sm.SeatObjectives(friction=friction)
    F = obj.evaluate_batch_exact(X)
    for x, f in zip(X, F):
        f_r, tr = model.resonance(space_.seat_with(SeatParams(), x), 0.5, 20.0, friction)
        assert f[0] == pytest.approx(tr, rel=1e-9)
        assert f[1] == pytest.approx(f_r, abs=1e-6)


def test_robust_objectives_are_worst_case_over_scenarios():
    scen = sm.scenarios_from_lists([50.0, 100.0], [0.18, 0.25])
    assert len(scen) == 4
    obj = sm.SeatObjectives(scenarios=scen)
    x = np.array([40.0, 5.0, 30.0, 1.0])
    each = np.array([sm.seat_objectives(obj.seat(x, s), "equivalent") for s in scen])
    np.testing.assert_allclose(obj.evaluate_one(x), each.max(axis=0))
    np.testing.assert_allclose(
        obj.evaluate_batch_exact(x[None])[0], each.max(axis=0), rtol=1e-9, atol=1e-6
    )
    with pytest.raises(ValueError):  # above l1 + l2: SeatParams refuses it
        sm.SeatObjectives(scenarios=sm.scenarios_from_lists([], [0.5]))


def test_coulomb_objectives_equal_seat_analysis_on_a_simulated_sweep():
    sweep = sm.SweepSettings(rate_hz=100.0, duration_s=40.0, rms_mps2=2.0)
    x = np.array([45.74, 4.83, 36.73, 1.16])
    p = space_.seat_with(SeatParams(), x)
    tr, f = sm.coulomb_objectives(p, 0.5, 20.0, sweep)
    # independently: the rig sweep through the coulomb model, read by analyze_records
    exc = excitations.RmsSweep(100.0, f_start_hz=0.5, f_end_hz=20.0, rms_mps2=2.0, duration_s=40.0)
    u, freq = exc.generate(4000)
    seat = model.simulate(p, u, 100.0, "coulomb").cushion_acceleration
    t = np.arange(4000) / 100.0
    ref = analysis.analyze_records(
        t, u, t, seat, {"band_low_hz": 0.5, "band_high_hz": 20.0}, excitation_frequency=freq
    )
    assert (tr, f) == (ref.peak_transmissibility, ref.resonance_frequency_hz)
    assert 1.0 < tr < 3.0 and 0.5 < f < 5.0
    obj = sm.SeatObjectives(friction="coulomb", sweep=sweep)
    np.testing.assert_array_equal(obj.evaluate_one(x), [tr, f])


@pytest.mark.slow  # starts a process pool
def test_coulomb_process_pool_equals_serial():
    sweep = sm.SweepSettings(rate_hz=100.0, duration_s=20.0)
    obj = sm.SeatObjectives(friction="coulomb", sweep=sweep)
    X = np.array([[45.74, 4.83, 36.73, 1.16], [30.0, 10.0, 20.0, 2.0]])
    with TrueModelEvaluator(PaperProblem(obj), workers=2) as ev:
        assert ev.uses_pool
        F = ev(X)
        assert ev.count == 2 and ev.describe() == "process pool of 2"
    np.testing.assert_array_equal(F, np.array([obj.evaluate_one(x) for x in X]))
    assert not TrueModelEvaluator(PaperProblem(sm.SeatObjectives()), workers=2).uses_pool


def test_non_dominated_and_spread_subset():
    F = np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [5.0, 1.0], [2.0, 2.0], [1.0, 6.0]])
    assert list(fronts.non_dominated(F)) == [0, 1, 3]
    idx = fronts.spread_subset(np.array([[i, 10 - i] for i in range(11)], float), 3)
    assert list(idx) == [0, 5, 10]


def test_hypervolume_subset_fills_the_largest_gaps_first():
    # a convex front: the greedy pick adds most hypervolume at each step (Guerreiro 2016)
    t = np.linspace(0.0, 1.0, 41)
    F = np.c_[t, (1.0 - np.sqrt(t)) ** 2] * 0.9
    ref = np.array([1.0, 1.0])
    idx = fronts.hypervolume_subset(F, 5, ref)
    assert len(idx) == 5 == len(set(idx.tolist()))
    hv = Hypervolume(ref_point=ref)
    h = hv.do(F[idx])
    assert h > hv.do(F[fronts.spread_subset(F, 5)])
    # each pick is the best single addition given those before it
    first = max(range(len(F)), key=lambda i: hv.do(F[i : i + 1]))
    assert idx[0] == first
    # rows already verified count: the pick goes elsewhere, never onto them
    base = F[[first]]
    again = fronts.hypervolume_subset(F, 5, ref, base)
    assert first not in again.tolist() and hv.do(np.vstack([base, F[again]])) >= h


def test_start_sampling_puts_the_start_designs_first_and_draws_the_rest_as_pymoo_does():
    from pymoo.core.problem import Problem
    from pymoo.operators.sampling.rnd import FloatRandomSampling

    prob = Problem(n_var=2, n_obj=1, xl=np.zeros(2), xu=np.ones(2))
    start = np.array([[0.5, 0.5], [2.0, -1.0]])
    X = nsga.StartSampling(start).do(prob, 6, random_state=np.random.default_rng(3)).get("X")
    R = FloatRandomSampling().do(prob, 6, random_state=np.random.default_rng(3)).get("X")
    np.testing.assert_array_equal(X[:2], [[0.5, 0.5], [1.0, 0.0]])  # clipped to the bounds
    np.testing.assert_array_equal(X[2:], R[2:])
    assert len(nsga.StartSampling(np.zeros((9, 2))).do(prob, 4).get("X")) == 4


def test_hypervolume_subset_skips_rows_that_add_nothing():
    F = np.array([[0.2, 0.8], [0.5, 0.5], [0.6, 0.6], [1.2, 0.1], [0.5, 0.5], [np.nan, 0.1]])
    idx = fronts.hypervolume_subset(F, 10, [1.0, 1.0])
    # (0.6, 0.6) is dominated, (1.2, 0.1) beyond the reference point, a duplicate adds 0
    assert sorted(idx.tolist()) in ([0, 1], [0, 4])
    assert len(fronts.hypervolume_subset(F, 10, [0.1, 0.1])) == 0


# --------------------------------------------------------------------------- GA-BP


def _metrics(Y_true, Y_pred) -> dict:
    return mt.output_metrics(Y_true, Y_pred, ("tr", "f_hz"))


def _toy_data(n=20, seed=0):
    rng = np.random.default_rng(seed)
    X = torch.as_tensor(rng.uniform(-1, 1, (n, 4)))
    Y = torch.stack([torch.sin(X[:, 0]) + X[:, 1] ** 2, X[:, 2] * X[:, 3]], dim=1)
    return X, Y


def test_n_weights_is_37_for_the_paper_network():
    assert gabp.n_weights(4, 5, 2) == 37


def test_ga_population_batched_equals_per_individual():
    X, Y = _toy_data()
    g = torch.Generator().manual_seed(0)
    pop = torch.randn((3, 50, 37), generator=g, dtype=torch.float64)
    Yb = Y[None].repeat(3, 1, 1)
    mask = torch.ones(3, len(X), dtype=torch.float64)
    mask[1, :5] = 0.0
    batched = gabp.batched_mse(pop, gabp.TrainingBatch(X, Yb, mask, 5))
    assert batched.shape == (3, 50)
    for m in range(3):
        keep = mask[m] > 0
        for p in range(50):
            out = gabp.forward_single(pop[m, p], X, 5)
            ref = ((out[keep] - Y[keep]) ** 2).mean()
            assert float(batched[m, p]) == pytest.approx(float(ref), rel=1e-12)


def test_ga_improves_training_error_over_generations():
    X, Y = _toy_data()
    st = gabp.GABPSettings(ga_generations=60)
    g = torch.Generator().manual_seed(1)
    mask = torch.ones(2, len(X), dtype=torch.float32)
    batch = gabp.TrainingBatch(X.float(), Y[None].repeat(2, 1, 1).float(), mask, st.hidden_neurons)
    best, hist = gabp.genetic_search(batch, st, g)
    hist = hist.numpy()
    assert hist.shape == (2, 61)
    assert np.all(np.diff(hist, axis=1) <= 1e-7)  # elitism: never worse
    assert np.all(hist[:, -1] < 0.5 * hist[:, 0])
    assert best.shape == (2, 37)


def _three_networks():
    """Toy data for 3 networks (seeded weights), the third trained on every other sample."""
    X, Y = _toy_data()
    w = torch.randn((3, 37), dtype=torch.float64, generator=torch.Generator().manual_seed(2))
    Yb = Y[None].repeat(3, 1, 1)
    mask = torch.ones(3, len(X), dtype=torch.float64)
    mask[2, ::2] = 0.0
    return w, gabp.TrainingBatch(X, Yb, mask, 5)


def test_bp_gradient_and_loss_reduction():
    w, batch = _three_networks()
    loss, grad = gabp.loss_and_gradient(w, batch)
    wa = w.clone().requires_grad_(True)
    la = gabp.batched_mse(wa[:, None, :], batch)[:, 0]
    la.sum().backward()
    assert_close(loss, la.detach())
    assert_close(grad, wa.grad)
    # and BP reduces the loss
    _, hist, _ = gabp.backpropagate(w, batch, gabp.GABPSettings(bp_epochs=300))
    assert hist.shape == (3, 301)
    assert np.all(hist[:, -1].numpy() < 0.3 * hist[:, 0].numpy())


# torch.optim's first use imports torch._dynamo (~3 s, ~4 s on a loaded machine), which nothing
# else in the unit tier loads (gabp writes Adam out to avoid it): the reference check is slow.
@pytest.mark.slow
def test_bp_adam_is_torch_optim_adam():
    w, batch = _three_networks()
    st = gabp.GABPSettings(bp_epochs=30)
    w_ours, _, _ = gabp.backpropagate(w, batch, st)
    wt = w.clone().requires_grad_(True)
    opt = torch.optim.Adam([wt], lr=0.01)
    for _ in range(30):
        opt.zero_grad()
        gabp.batched_mse(wt[:, None, :], batch)[:, 0].sum().backward()
        opt.step()
    assert_close(w_ours, wt.detach())


def test_train_gabp_fits_the_true_model_and_is_deterministic():
    space = space_.DesignSpace()
    X = space.latin_hypercube(30, np.random.default_rng(0))
    Y = sm.SeatObjectives().evaluate_batch_exact(X)
    st = gabp.GABPSettings(ga_generations=20, bp_epochs=300)
    a = gabp.train_gabp(X, Y, (space.xl, space.xu), st, seed=5)
    b = gabp.train_gabp(X, Y, (space.xl, space.xu), st, seed=5)
    assert_close(a.genomes, b.genomes, rtol=0, atol=0)
    assert a.bp_history[0, -1] < a.bp_history[0, 0] <= a.ga_history[0, 0]
    m = _metrics(Y, a.predict(X))
    assert m["tr"]["r2"] > 0.9 and m["f_hz"]["r2"] > 0.9


# --------------------------------------------------------------------------- GP, metrics


def test_gp_interpolates_a_smooth_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (40, 4))
    f = lambda Z: 1.5 + np.sin(3 * Z[:, 0]) + Z[:, 1] ** 2 + 0.1 * Z[:, 2]  # noqa: E731
    gp = gpm.GaussianProcess("matern52", restarts=1).fit(X, f(X))
    Z = rng.uniform(0, 1, (200, 4))
    assert np.sqrt(np.mean((gp.predict(Z) - f(Z)) ** 2)) < 0.03
    mu, sd = gp.predict(X[:5], return_std=True)
    np.testing.assert_allclose(mu, f(X[:5]), atol=1e-3)
    assert np.all(sd < 1e-2)
    assert gp.lengthscales[3] > gp.lengthscales[0]  # the unused input is the flattest
    sur = gpm.GPSurrogate(([0] * 4, [1] * 4), restarts=1).fit(X, np.column_stack([f(X), f(X)]))
    assert sur.predict(Z).shape == (200, 2)


def test_metrics_on_known_data():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    p = np.array([1.5, 2.0, 2.0, 4.0])
    m = mt.regression_metrics(y, p)
    assert m["mae"] == pytest.approx(0.375)
    assert m["rmse"] == pytest.approx(math.sqrt(1.25 / 4))
    assert m["r2"] == pytest.approx(1 - 1.25 / 5.0)
    both = _metrics(np.column_stack([y, 2 * y]), np.column_stack([p, 2 * y]))
    assert both["f_hz"] == {"r2": 1.0, "mae": 0.0, "rmse": 0.0}
    s = mt.summarize_metrics(
        [both, _metrics(np.column_stack([y, 2 * y]), np.column_stack([y, 2 * y]))]
    )
    assert s["tr"]["mae"] == pytest.approx(0.1875)
    assert s["tr"]["mae_sd"] == pytest.approx(np.std([0.375, 0.0], ddof=1))
    masks = mt.kfold_masks(10, 3, 2, np.random.default_rng(0))
    assert masks.shape == (2, 3, 10) and np.all(masks.sum(axis=1) == 1)


# --------------------------------------------------------------------------- NSGA-II, decision


def test_nsga2_front_is_non_dominated():
    space = space_.DesignSpace()

    class Quadratic:
        def predict(self, X):
            U = space.to_unit(X)
            return np.column_stack([(U**2).sum(1), ((U - 1) ** 2).sum(1)])

    X, F = nsga.run_nsga2(
        nsga.SurrogateProblem(PaperProblem(sm.SeatObjectives()), Quadratic()),
        nsga.nsga_settings(pl.OptimizerConfig(), 30, 40),
        seed=1,
    )
    assert len(F) >= 10 and np.all(space.contains(X))
    for i in range(len(F)):
        dominated = np.all(F[i] >= F, axis=1) & np.any(F[i] > F, axis=1)
        assert not dominated.any()
    np.testing.assert_allclose(F, Quadratic().predict(X))


def test_decision_rules_on_a_known_front():
    F = np.array([[0.0, 1.0], [0.1, 0.5], [0.2, 0.2], [0.5, 0.1], [1.0, 0.0]])
    assert fronts.knee_point(F) == 2
    assert fronts.knee_point(F * [3.0, 0.01] + [1.0, 2.0]) == 2  # scale-free
    assert fronts.asf_point(F, [0.5, 0.5]) == 2
    assert fronts.asf_point(F, [0.9, 0.1]) == 3  # tolerates more TR
    assert fronts.asf_point(F, [0.1, 0.9]) == 1
    assert fronts.select(F, "knee") == 2
    assert fronts.select(F[:, 1:], "knee") == 4  # one objective: its minimum
    # improve: the lowest first objective among designs no worse than the baseline in the
    # other; none is: the knee
    assert fronts.select(F, "improve", baseline=[0.6, 0.5]) == 1
    assert fronts.select(F, "improve", baseline=[0.6, 0.05]) == 4
    assert fronts.select(F, "improve", baseline=[0.0, -1.0]) == 2
    with pytest.raises(ValueError, match="needs the baseline"):
        fronts.select(F, "improve")


@pytest.mark.slow  # paper_run: the paper's whole configuration, ~7 s on an idle core
def test_auto_decision_is_the_problems_own_rule(paper_run):
    from seat_optimizer.problems import PROBLEMS

    assert pl.OptimizerConfig().decision == "auto"
    assert paper_run["selected"]["rule"] == "knee" == PROBLEMS["paper"].decision
    assert PROBLEMS["comfort"].decision == "improve"


def test_hypervolume_of_a_known_front():
    F = np.array([[0.5, 0.5]])
    assert fronts.hypervolume(F, [1.0, 1.0], [0, 0], [1, 1]) == pytest.approx(0.25)
    assert fronts.hypervolume(F * 2, [2.0, 2.0], [0, 0], [2, 2]) == pytest.approx(0.25)
    assert fronts.hypervolume(np.array([[1.5, 0.2]]), [1.0, 1.0], [0, 0], [1, 1]) == 0.0


# --------------------------------------------------------------------------- config


def test_absurd_configs_are_refused_with_a_reason():
    with pytest.raises(ValueError, match=r"ga_population.*maximum"):
        pl.OptimizerConfig(ga_population=10**7)
    with pytest.raises(ValueError, match="nsga_population"):
        pl.OptimizerConfig.from_mapping({"nsga_population": 10**7})
    with pytest.raises(ValueError, match="NSGA-II population x generations"):
        pl.OptimizerConfig(nsga_population=10000, nsga_generations=100000)
    with pytest.raises(ValueError, match="tensor"):
        pl.OptimizerConfig(surrogate="gabp", ga_population=10000, samples=5000, accuracy_seeds=100)
    with pytest.raises(ValueError, match="linear friction mode"):
        pl.OptimizerConfig(problem="paper", friction="coulomb", reference_front=True)
    with pytest.raises(ValueError, match="K1_min"):
        pl.OptimizerConfig(K1_min_N_per_mm=90.0, K1_max_N_per_mm=20.0)
    with pytest.raises(ValueError, match="unknown optimizer setting"):
        pl.OptimizerConfig.from_mapping({"populaton": 5})
    with pytest.raises(ValueError, match="asf_weights"):
        pl.OptimizerConfig(asf_weights="1,2,3")
    with pytest.raises(ValueError, match="integer"):
        pl.OptimizerConfig.from_mapping({"samples": 30.5})
    assert pl.OptimizerConfig.from_mapping({"learning_rate": 1}).learning_rate == 1.0


def test_spec_table_and_config_files(tmp_path):
    cfg = pl.OptimizerConfig()
    assert list(cfg.to_dict()) == list(pl.OPTIMIZER_SETTINGS)
    for name, spec in pl.OPTIMIZER_SETTINGS.items():
        assert spec.description and spec.unit
        assert getattr(cfg, name) == spec.default
    flat = tmp_path / "flat.yaml"
    flat.write_text("samples: 40\nsurrogate: gp\n")
    assert config.load_config_file(flat).samples == 40
    ros = tmp_path / "ros.yaml"
    ros.write_text("/**:\n  ros__parameters:\n    seed: 7\n    learning_rate: 1\n")
    c = config.load_config_file(ros)
    assert c.seed == 7 and c.learning_rate == 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("ga_population: 10000000\n")
    with pytest.raises(ValueError, match="ga_population"):
        config.load_config_file(bad)


# --------------------------------------------------------------------------- pipeline


def test_same_seed_same_result_and_verification_is_true_simulation():
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, "seed": 3})
    a = pl.run_optimization(cfg)
    b = pl.run_optimization(cfg)
    assert _without_timing(a) == _without_timing(b)
    c = pl.run_optimization(cfg.replace(seed=4))
    assert c["pareto_front"] != a["pareto_front"]
    for row in a["pareto_front"]:
        p = space_.seat_with(SeatParams(), space_.design_from_dict(row))
        f_r, tr = model.resonance(p, 0.5, 20.0, "equivalent")
        assert (row["tr"], row["f_hz"]) == (tr, f_r)


@pytest.mark.parametrize("surrogate", ["gabp", "gp"])
def test_pipeline_without_accuracy_assessment(surrogate):
    cfg = pl.OptimizerConfig.from_mapping(
        {
            **SMALL,
            "surrogate": surrogate,
            "gp_restarts": 0,
            "accuracy_seeds": 0,
            "holdout_samples": 0,
        }
    )
    res = pl.run_optimization(cfg)
    s = res["surrogate"]
    assert s["cv"] is None and s["holdout"] is None and s["source"] == "train"
    assert set(s["tr"]) == {"r2", "mae", "rmse"}
    assert res["true_simulations"]["holdout"] == 0
    # the assessment never changes the model: same front with and without it
    full = pl.run_optimization(cfg.replace(accuracy_seeds=2, holdout_samples=10))
    assert full["pareto_front"] == res["pareto_front"]


def test_gp_infill_pipeline_small():
    cfg = pl.OptimizerConfig.from_mapping(
        {**SMALL, "surrogate": "gp", "gp_restarts": 0, "infill_rounds": 2, "infill_points": 4}
    )
    res = pl.run_optimization(cfg)
    assert len(res["infill"]) == 2
    assert res["true_simulations"]["infill"] == sum(r["added"] for r in res["infill"])
    assert (
        res["surrogate"]["final_model"]["train_samples"] == 12 + res["true_simulations"]["infill"]
    )
    assert res["selected"]["on_verified_front"]


def test_progress_reports_every_stage_monotonically():
    cfg = pl.OptimizerConfig.from_mapping(
        {**SMALL, "surrogate": "gp", "gp_restarts": 0, "infill_rounds": 2, "infill_points": 3}
    )
    seen = []
    pl.run_optimization(cfg, progress=lambda st, g, f: seen.append((st, g, f)))
    fracs = [f for _, _, f in seen]
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(fracs))
    assert seen[-1] == ("done", 0, 1.0)
    assert {st for st, _, _ in seen} >= {
        "sampling",
        "holdout",
        "gp",
        "nsga2",
        "infill",
        "verification",
    }


def test_cancel_stops_within_one_generation():
    cfg = pl.OptimizerConfig.from_mapping({**SMALL, "nsga_generations": 50})
    seen = []
    flag = {"on": False}

    def progress(stage, gen, frac):
        seen.append((stage, gen))
        if stage == "nsga2" and gen == 3:
            flag["on"] = True

    with pytest.raises(pl.OptimizationCancelled) as err:
        pl.run_optimization(cfg, progress=progress, cancel=lambda: flag["on"])
    assert err.value.stage == "nsga2" and err.value.generation == 3
    assert seen[-1] == ("nsga2", 3)
    # in the GA: stops at the generation after the flag
    flag2 = {"on": False}

    def progress2(stage, gen, frac):
        if stage == "ga" and gen == 2:
            flag2["on"] = True

    with pytest.raises(pl.OptimizationCancelled) as err:
        pl.run_optimization(cfg, progress=progress2, cancel=lambda: flag2["on"])
    assert (err.value.stage, err.value.generation) == ("ga", 2)


@pytest.mark.slow  # paper_run (shared with the test above)
def test_paper_configuration_on_the_linear_model(paper_run):
    res = paper_run
    for key in (
        "config",
        "samples",
        "surrogate",
        "pareto_front",
        "selected",
        "baseline",
        "hypervolume",
        "timing_s",
    ):
        assert key in res
    assert res["samples"] == 30
    assert res["surrogate"]["network"] == {"layers": [4, 5, 2], "weights": 37}
    for obj in ("tr", "f_hz"):
        assert set(res["surrogate"][obj]) >= {"r2", "mae", "rmse"}
        assert res["surrogate"]["holdout"]["runs"] == 10
    assert res["true_simulations"]["verification"] <= 50
    sel = res["selected"]
    assert set(sel["params"]) == set(space_.DESIGN_KEYS)
    assert set(sel["predicted"]) == set(sel["simulated"]) == {"tr", "f_hz"}
    p = space_.seat_with(SeatParams(), space_.design_from_dict(sel["params"]))
    f_r, tr = model.resonance(p, 0.5, 20.0, "equivalent")
    assert (sel["simulated"]["tr"], sel["simulated"]["f_hz"]) == (tr, f_r)
    assert sel["relative_error_pct"]["tr"] == pytest.approx(
        100 * abs(sel["predicted"]["tr"] - tr) / tr
    )
    F = np.array([[r["tr"], r["f_hz"]] for r in res["pareto_front"]])
    assert len(fronts.non_dominated(F)) == len(F)
    for r in res["pareto_front"]:
        assert r["tr_error_pct"] == pytest.approx(100 * abs(r["tr_predicted"] - r["tr"]) / r["tr"])
    b = res["baseline"]
    f0, tr0 = model.resonance(SeatParams(), 0.5, 20.0, "equivalent")
    assert (b["tr"], b["f_hz"]) == (tr0, f0)
    assert b["best_sample"] is not None
    assert 0 < res["hypervolume"]["verified"] <= 1
    assert res["timing_s"]["total"] < 60


def test_settings_table_matches_the_papers_tables():
    # the one home of the paper's defaults, against ../shared/paper/tables.json
    cfg = pl.OptimizerConfig.preset("paper")
    t3, ga = TABLES["table3_gabp"], TABLES["nsga2"]
    assert {k: cfg[k] for k in t3 if k != "training_samples"} == {
        k: v for k, v in t3.items() if k != "training_samples"
    }
    assert cfg.samples == t3["training_samples"]
    assert gabp.GABPSettings.from_settings(cfg) == gabp.GABPSettings()
    assert (gabp.GABPSettings().hidden_neurons, gabp.GABPSettings().ga_population) == (5, 50)
    assert {k: cfg[f"nsga_{k}"] for k in ga} == ga
    for var in space_.DESIGN_KEYS:
        name, unit = var.split("_", 1)
        assert [cfg[f"{name}_min_{unit}"], cfg[f"{name}_max_{unit}"]] == TABLES["design_bounds"][
            var
        ]
    assert space_.space_from_settings(cfg) == space_.DesignSpace()
    paper = {**settings.default_settings(), **config.PRESETS["paper"], **presets.PIPELINES["paper"]}
    assert paper == cfg.to_dict()
    assert cfg.problem == "paper" and cfg.surrogate == "gabp" and cfg.infill_rounds == 0
    assert (cfg.verify_points, cfg.surrogate_sd_penalty) == (50, 1.0)
    assert pl.OptimizerConfig().problem == "comfort"  # the default problem


def test_presets_are_named_override_sets():
    imp = pl.OptimizerConfig.improved(seed=3)
    assert imp == pl.OptimizerConfig.preset("improved", seed=3)
    changed = {k for k, v in imp.items() if v != pl.OptimizerConfig()[k]}
    assert changed == {"pipeline", "seed"}  # the improved pipeline is the defaults'
    default = pl.OptimizerConfig()
    assert (default.surrogate, default.infill_rounds, default.surrogate_sd_penalty) == (
        "gp",
        6,
        0.0,
    )
    # the paper problem runs the paper's pipeline unless told otherwise; explicit values win
    paper = pl.OptimizerConfig(problem="paper")
    assert paper == pl.OptimizerConfig.preset("paper").replace(pipeline="auto")
    assert (paper.surrogate, paper.samples, paper.infill_rounds) == ("gabp", 30, 0)
    assert pl.OptimizerConfig(problem="paper", samples=20, surrogate="gp").samples == 20
    other = pl.OptimizerConfig(problem="paper", pipeline="improved")
    assert other == default.replace(problem="paper", pipeline="improved")
    comfort_gabp = pl.OptimizerConfig(pipeline="paper")  # the demo's --paper-pipeline
    assert (comfort_gabp.problem, comfort_gabp.surrogate, comfort_gabp.samples) == (
        "comfort",
        "gabp",
        30,
    )
    assert paper.replace(seed=2) == pl.OptimizerConfig(problem="paper", seed=2)
    for name in config.PRESETS:  # every preset is valid against the table
        pl.OptimizerConfig.preset(name)
    # 20 LHS samples + 6 rounds x 5 infill + 50 verified = 100 true simulations (issue 10's
    # budget), the searches on the improving part of the front, the last one 100 designs
    assert imp.samples + imp.infill_rounds * imp.infill_points + imp.verify_points == 100
    assert (imp.front_region, imp.nsga_final_population, imp.closed_forms) == (
        "improving",
        100,
        "exact",
    )
    # the paper's pipeline: the whole front, Table 3's NSGA-II in every run
    assert (paper.front_region, paper.nsga_final_population, paper.verify_points) == (
        "whole",
        0,
        50,
    )
    with pytest.raises(ValueError, match="unknown preset"):
        pl.OptimizerConfig.preset("fast")
    with pytest.raises(TypeError):
        config.PRESETS["improved"]["samples"] = 5


def test_config_is_an_immutable_validated_mapping():
    cfg = pl.OptimizerConfig(samples=40)
    assert cfg.samples == cfg["samples"] == 40 and "samples" in cfg
    assert pl.OptimizerConfig().samples == 20
    with pytest.raises(AttributeError, match="immutable"):
        cfg.samples = 5
    with pytest.raises(AttributeError, match="no optimizer setting"):
        cfg.no_such_setting  # noqa: B018
    assert cfg.replace(samples=20) == pl.OptimizerConfig()
    assert hash(cfg.replace(samples=20)) == hash(pl.OptimizerConfig())
    assert repr(cfg) == "OptimizerConfig(samples=40)"
    import pickle

    assert pickle.loads(pickle.dumps(cfg)) == cfg


def test_docs_list_every_optimizer_setting():
    doc = (Path(__file__).resolve().parents[1] / "docs/interfaces.md").read_text()
    head = "### Parameters: optimization (also the keys of `optimize --config YAML`)\n\n"
    start = doc.index(head) + len(head)
    rows = doc[start : doc.index("\n\n", start)].split("\n")[2:]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    assert [c[0].strip("`") for c in cells] == list(pl.OPTIMIZER_SETTINGS)
    for c in cells:
        spec = pl.OPTIMIZER_SETTINGS[c[0].strip("`")]
        assert (c[1], c[2], c[4]) == (str(spec.default), spec.unit, spec.description)
