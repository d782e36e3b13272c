"""The paper problem end to end, seeds 1 and 7 (`optimize --problem paper --seed N`): the
paper pipeline (GA-BP) predicts nothing non-physical and is honest about what it cannot
predict; the improved pipeline (GP + infill) predicts its selected design within 1 %.
Accuracy runs off: they have streams of their own and never change the front.
"""

from __future__ import annotations

import numpy as np
import pytest

from seat_optimizer import pipeline as pl

pytestmark = pytest.mark.slow


def _predicted(res) -> np.ndarray:
    return np.array([[row["tr"], row["f_hz"]] for row in res["predicted_front"]])


@pytest.mark.parametrize("seed", [1, 7])
def test_paper_pipeline_predicts_nothing_non_physical_and_warns_when_off(seed):
    res = pl.run_optimization(pl.OptimizerConfig.preset("paper", seed=seed, accuracy_seeds=0))
    P = _predicted(res)
    assert len(P) and np.all(P > 0)
    # nothing below the widened range of the samples: TR >= 1 on this seat everywhere
    assert P[:, 0].min() > 0.95
    sel = res["selected"]
    assert sel["relative_error_pct"]["tr"] <= 5.0
    for name, err in sel["relative_error_pct"].items():
        if err > 5.0:  # f at the front is a flat bump's argmax: the result says so
            assert any(f"predicted {name} is" in w for w in res["warnings"])
    assert res["status"] == ("WARN" if res["warnings"] else "OK")
    assert len(res["pareto_front"]) >= (10 if seed == 7 else 3)


@pytest.mark.parametrize("seed", [1, 7])
def test_improved_pipeline_predicts_its_selected_design_within_one_percent(seed):
    res = pl.run_optimization(
        pl.OptimizerConfig.improved(problem="paper", seed=seed, accuracy_seeds=0)
    )
    assert np.all(_predicted(res) > 0)
    assert max(res["selected"]["relative_error_pct"].values()) <= 1.0
    assert len(res["pareto_front"]) >= 10
    assert res["status"] == "OK", res["warnings"]
