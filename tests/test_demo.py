"""The README's main job: `demo` runs the suite as real processes over DDS."""

import json
import subprocess

import pytest

from seat_bringup.demo import OPTIMIZER_FRICTION
from seat_sim import model, rig
from seat_sim.params import SeatParams

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]


def run_demo(tmp_path, *extra, sweep_s=40, input_s=60, timeout=1500):
    return subprocess.run(
        ["demo", "--output", str(tmp_path), "--sweep-duration", str(sweep_s)]
        + ["--input-duration", str(input_s), "--optimize-timeout", "1200"]
        + ["--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return out, run_demo(out)


def test_demo_writes_the_bag_summary_figures_and_report(demo_run):
    out, done = demo_run
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    before, after = summary["before"], summary["after"]
    # the live analyzer read the default seat, in the optimizer's friction mode, through the
    # sweep from rest (stop, restart, analyzer reset, start): its exact peak, or where the
    # mode is the friction model as the simulated rig reads the same sweep
    seat = SeatParams(friction=OPTIMIZER_FRICTION)
    if seat.friction in model.LINEAR_MODES:
        f_ref, tr_ref = model.resonance(seat)
        band = (f_ref - 0.08, f_ref + 0.08)
    else:
        curve, f_ref, tr_ref = rig.sweep_transmissibility(seat, fs=200.0, duration_s=40.0)
        # a friction-damped peak is flat: its frequency is only defined to within the band
        # where the reference curve is within 1 % of its peak (0.9-1.3 Hz on this seat)
        near = curve.frequency_hz[(curve.magnitude >= 0.99 * tr_ref) & (curve.frequency_hz >= 0.5)]
        band = (near.min() - 0.02, near.max() + 0.02)
    assert before["peak_transmissibility"] == pytest.approx(tr_ref, rel=0.02)
    assert band[0] <= before["resonance_frequency_hz"] <= band[1], (f_ref, band)
    # under the floor input (EM3, the optimizer's realisation) the optimized seat is better
    # on what it was optimized for, measured live, and meets every limit
    bi, ai = summary["before_input"], summary["after_input"]
    assert summary["input"] == "EM3"
    assert ai["seat_value"] < 0.9 * bi["seat_value"] and ai["seat_aw"] < bi["seat_aw"]
    rows = summary["constraints"]
    assert rows and all(r["met"] for r in rows)
    report_md = (out / "report.md").read_text()
    assert "## Under the floor input EM3" in report_md and "Active constraints:" in report_md
    for r in rows:
        if r["active"]:
            assert f"| {r['name']} " in report_md
    assert summary["after_input_travel"]["travel_peak_mm"] < 50.0  # within the stroke
    # and its rig sweep was measured too (the TR curve of the report)
    assert after["peak_transmissibility"] is not None and after["resonance_frequency_hz"]
    for name in ("transmissibility.png", "pareto_front.png", "weighted_histories.png"):
        assert (out / name).stat().st_size > 20000
    report = (out / "report.md").read_text()
    assert "![Pareto front](pareto_front.png)" in report
    assert (out / "demo_bag" / "metadata.yaml").is_file()


def test_demo_recorded_bag_holds_both_sweeps(demo_run):
    out, done = demo_run
    assert done.returncode == 0
    from seat_common import bag as bag_io

    counts = bag_io.bag_message_counts(out / "demo_bag")
    # both sweeps (2 x 40 s) and both input runs (2 x 60 s) at 200 Hz; the recorder stops
    # between two batches of a tick
    assert min(counts["/seat/floor/imu"], counts["/seat/cushion/imu"]) >= 2 * 100 * 200
    assert abs(counts["/seat/floor/imu"] - counts["/seat/cushion/imu"]) <= 200
    assert counts.get("/seat/transmissibility", 0) > 10


def test_demo_fails_clearly_when_a_service_does_not_answer(tmp_path):
    # the shortest stages the demo takes: the optimizer is asked after them
    done = run_demo(tmp_path, "--optimize-timeout", "0.01", sweep_s=20, input_s=20)
    assert done.returncode == 1
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("demo: error:") and "did not answer in time" in last
