"""Issue 10's "Done when": `optimize --problem comfort --input EM3 --seed 1` (the default
pipeline, GP + infill: no --improved) and the same under a recorded bag return an interior
design, >= 15 % lower SEAT than the default seat, every constraint met, >= 10 distinct
verified designs on the front, the selection predicted within 1 %; and the design,
simulated by `simulate` and read by `analyze_bag`, shows it.

The accuracy figures (CV over seeds, hold-out) run on random streams of their own and never
change the optimised model or the front (docs/optimizer.md), so they are switched off here
to keep the runs short; everything checked is what the full default run returns.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from seat_optimizer.space import DESIGN_KEYS, PAPER_BOUNDS

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / ".venv" / "bin"
FAST = ["-p", "accuracy_seeds=0", "-p", "holdout_samples=0"]


def _optimize(tmp_path: Path, name: str, source: str) -> dict:
    out = tmp_path / f"{name}.json"
    done = subprocess.run(
        [str(BIN / "optimize"), "--problem", "comfort", "--input", source, "--seed", "1"]
        + ["--quiet", "--json", str(out), *FAST],
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def em3(tmp_path_factory):
    return _optimize(tmp_path_factory.mktemp("comfort"), "em3", "EM3")


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return _optimize(tmp_path_factory.mktemp("comfort"), "bag", str(ROOT / "bags/em6_random"))


def _check_done_when(res: dict) -> None:
    sel = res["selected"]
    x = np.array([sel["params"][k] for k in DESIGN_KEYS])
    span = np.array([hi - lo for lo, hi in PAPER_BOUNDS])
    at_bound = [min(v - lo, hi - v) <= 0.01 * s for v, (lo, hi), s in zip(x, PAPER_BOUNDS, span)]
    assert sum(at_bound) <= 1, sel["params"]
    base = res["baseline"]["seat"]
    assert sel["simulated"]["seat"] <= 0.85 * base
    assert sel["simulated"]["travel_mm"] <= res["baseline"]["travel_mm"]  # gives up no travel
    assert res["constraints"] and all(c["met"] for c in res["constraints"])
    front = res["pareto_front"]
    distinct = {tuple(np.round([p[k] for k in DESIGN_KEYS], 3)) for p in front}
    assert len(distinct) >= 10 and len({round(p["seat"], 4) for p in front}) >= 10
    for key in ("seat", "travel_mm"):
        assert abs(sel["relative_error_pct"][key]) <= 1.0
    assert res["evaluation"] == "time_domain" and res["friction"] == "coulomb"
    assert res["true_simulations"]["optimization_total"] <= 100
    assert res["config"]["surrogate"] == "gp" and res["config"]["infill_rounds"] > 0


def test_comfort_under_em3_meets_issue_10(em3):
    _check_done_when(em3)
    assert em3["input"]["input"] == "EM3" and em3["occupants_kg"] == [52.0, 103.0]


def test_comfort_under_a_bag_meets_issue_10(bag):
    _check_done_when(bag)
    assert bag["input"]["kind"] == "bag" and bag["input"]["duration_s"] > 100


def _analyzed_seat(tmp_path: Path, name: str, seat: dict, mass: float) -> float:
    """SEAT of `seat` [SI] with `mass` on the cushion under EM3 (the optimizer's
    realisation: seed 1, 300 s at 200 Hz), simulated and read back by analyze_bag.
    """
    bag_dir = tmp_path / name
    params = [a for k, v in {**seat, "load_mass": mass}.items() for a in ("-p", f"{k}={v}")]
    sim = subprocess.run(
        [str(BIN / "simulate"), "--excitation", "em", "--em-class", "EM3", "--seed", "1"]
        + ["--duration", "300", "--rate", "200", "--quiet", "--output", str(bag_dir), *params],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert sim.returncode == 0, sim.stderr[-2000:]
    out = tmp_path / f"{name}.analysis.json"
    ana = subprocess.run(
        [str(BIN / "analyze_bag"), str(bag_dir), "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert ana.returncode == 0, ana.stderr[-2000:]
    return json.loads(out.read_text())["seat_value"]


def test_the_em3_design_verified_by_simulate_and_analyze_bag(em3, tmp_path):
    """The selected seat, run by `simulate` and read by `analyze_bag` (an independent
    reader), at the occupant that decides its SEAT: the optimizer's value and >= 15 %
    better than the default seat there.
    """
    per = {d["load_mass_kg"]: d["seat"] for d in em3["baseline_per_occupant"]}
    worst = max(per, key=per.get)
    default = {"K1": 21660.0, "C1": 3598.0, "K2": 56470.0, "C2": 336.1}
    before = _analyzed_seat(tmp_path, "default", default, worst)
    after = _analyzed_seat(tmp_path, "selected", em3["selected"]["params_si"], worst)
    assert after <= 0.85 * before
    assert before == pytest.approx(per[worst], rel=0.03)
    assert after <= em3["selected"]["simulated"]["seat"] * 1.03


def test_designs_run_in_a_process_pool_with_the_same_numbers():
    """The comfort problem's true model goes through the executor interface: a pool of
    2 spawned workers rebuilds the problem from its settings and gives identical outputs.
    """
    from seat_optimizer.executors import TrueModelEvaluator
    from seat_optimizer.problems import build_problem
    from seat_optimizer.settings import check_settings

    problem = build_problem(check_settings({"input": "EM3", "input_duration_s": 60.0}))
    X = np.array([[21.66, 3.598, 56.47, 0.3361], [30.0, 2.0, 40.0, 0.5], [20.0, 2.7, 25.3, 2.3]])
    with TrueModelEvaluator(problem, workers=2) as ev:
        pooled = ev(X)
        assert ev.describe() == "process pool of 2" and ev.count == 3
    serial = np.array([problem.evaluate(x) for x in X])
    np.testing.assert_array_equal(pooled, serial)
