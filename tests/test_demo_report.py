"""The demo's report of the comfort story, from plain stage data and a recorded bag: the
input stages' SEAT / a_w / VDV and travel, the constraints with both seats' values and
margins, the active ones named (no ROS graph: the demo gathers this data live).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from seat_bringup import report

pytestmark = pytest.mark.ros  # reads a bag

BAG = Path(__file__).resolve().parents[1] / "bags" / "em6_random"


def _stage(name: str, t0: float, t1: float, seat: float, aw: float) -> report.StageMeasurement:
    f = list(np.geomspace(0.5, 20.0, 50))
    return report.StageMeasurement(
        name=name,
        frequency_hz=f,
        magnitude=list(1.0 / (1.0 + (np.asarray(f) / 2.0) ** 2)),
        coherence=[1.0] * 50,
        metrics={
            "seat_value": seat,
            "seat_aw": aw,
            "seat_vdv": 3.0 * aw,
            "floor_aw": 1.0,
            "peak_transmissibility": 1.2,
            "resonance_frequency_hz": 1.3,
        },
        seat={"K1": 21660.0},
        t_start_s=t0,
        t_end_s=t1,
    )


def _constraint(name, limit, sense, value, active):
    return {
        "name": name,
        "unit": "mm",
        "limit": limit,
        "sense": sense,
        "value": value,
        "met": True,
        "active": active,
        "source": "a limit",
    }


OPTIMIZATION = {
    "config": {"surrogate": "gp"},
    "baseline": {"seat": 1.0, "travel_mm": 11.0, "tr": 1.3, "f_hz": 1.3, "sag_mm": 18.0},
    "selected": {
        "params": {"K1_N_per_mm": 20.0, "C1_Ns_per_mm": 2.7, "K2_N_per_mm": 25.3},
        "predicted": {"seat": 0.79, "travel_mm": 10.8, "tr": 1.37, "f_hz": 1.18},
        "simulated": {"seat": 0.80, "travel_mm": 10.8, "tr": 1.36, "f_hz": 1.18},
    },
    "pareto_front": [{"seat": 0.8 + 0.01 * i, "travel_mm": 11.0 - i} for i in range(5)],
    "constraints": [
        _constraint("sag_mm", 40.0, "<=", 39.9, True),
        _constraint("zeta_cushion_min", 0.05, ">=", 0.71, False),
    ],
}


def _travel_from_bag(t0: float, t1: float) -> np.ndarray:
    """Suspension deflection of /seat/joint_states in [t0, t1] by the mcap library's own
    ROS 2 decoder (independent of seat_common.bag).
    """
    out = []
    with open(next(BAG.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=["/seat/joint_states"]):
            t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            if t0 <= t <= t1:
                out.append(msg.position[list(msg.name).index("suspension")])
    return np.asarray(out)


def test_report_tells_the_comfort_story(tmp_path):
    stages = (
        _stage("before", 0.0, 60.0, 1.0, 1.1),
        _stage("after", 60.0, 119.0, 0.8, 0.9),
    )
    inputs = (
        _stage("before_input", 0.0, 60.0, 1.02, 1.07),
        _stage("after_input", 60.0, 119.0, 0.81, 0.85),
    )
    summary = report.write_outputs(
        tmp_path, *stages, OPTIMIZATION, {"total": 1.0}, str(BAG), inputs, "EM6"
    )
    assert summary["input_change_pct"]["seat_value"] == pytest.approx(100 * (0.81 / 1.02 - 1))
    for st in inputs:
        travel = _travel_from_bag(st.t_start_s, st.t_end_s)
        got = summary[f"{st.name}_travel"]
        assert got["travel_rms_mm"] == pytest.approx(1e3 * np.std(travel), rel=1e-9)
        assert got["travel_peak_mm"] == pytest.approx(1e3 * np.max(np.abs(travel)), rel=1e-9)
    rows = {r["name"]: r for r in summary["constraints"]}
    assert rows["sag_mm"]["baseline_value"] == 18.0
    assert rows["sag_mm"]["margin"] == pytest.approx(0.1)
    assert rows["sag_mm"]["baseline_margin"] == pytest.approx(22.0)
    assert rows["zeta_cushion_min"]["margin"] == pytest.approx(0.66)  # >=: value - limit
    md = (tmp_path / "report.md").read_text()
    assert "## Under the floor input EM6" in md
    assert "| SEAT (Wk) | 1.020 | 0.810 | -20.6 % |" in md
    assert "Active constraints: sag_mm. Every constraint is met." in md
    assert "| seat | 0.790 | 0.800 | -1.25 % |" in md
    assert json.loads((tmp_path / "summary.json").read_text())["input"] == "EM6"
    for name in ("transmissibility.png", "pareto_front.png", "weighted_histories.png"):
        assert (tmp_path / name).stat().st_size > 10000
