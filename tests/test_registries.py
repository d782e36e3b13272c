"""The excitation and metric registries: a kind and two metrics declared here, in the test
file, reach the generated run settings, simulate flags and simulator parameters, and the
analyze_bag JSON and summary, the analysis settings and the analyzer's /diagnostics.

The nodes run as real processes that register the same extras before their main().
"""

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from seat_analysis import cli_analyze_bag, metrics
from seat_common.settings import SettingSpec
from seat_sim import cli_simulate, excitations, simulation
from seat_sim.excitations.sine import FREQUENCY

REPO = Path(__file__).resolve().parents[1]
PYTHON = str(REPO / ".venv" / "bin" / "python")
BAG = REPO / "bags" / "sine_dwell_2hz"


class SquareWave(excitations.Excitation):
    """A square-wave floor acceleration of +-level: its r.m.s. is exactly the level."""

    name = "square"
    summary = "square wave (test)"
    run_settings = (
        SettingSpec("square_level_mps2", 1.0, "m/s^2", "square wave level", 0.0, 50.0),
        FREQUENCY,  # shared with sine: one parameter, used by both kinds
    )

    def __init__(self, fs, level_mps2, frequency_hz, duration_s=math.inf):
        super().__init__(fs, duration_s)
        self.level_mps2, self.frequency_hz = level_mps2, frequency_hz

    @classmethod
    def arguments(cls, settings, fs):
        return {"level_mps2": settings["square_level_mps2"], "frequency_hz": settings["frequency"]}

    def _block(self, k0, n):
        phase = np.mod(self.frequency_hz * self._times(k0, n), 1.0)
        return np.where(phase < 0.5, self.level_mps2, -self.level_mps2), np.full(n, 2.0)


_MSGS = (("geometry_msgs", "Vector3"), ("std_msgs", "Header"), ("builtin_interfaces", "Time"))
REFERENCE = SettingSpec("seat_db_reference", 1.0, "1", "SEAT of 0 dB (test)", 0.01, 10.0)
EXTRA_METRICS = (
    metrics.Metric(
        "peak", "m/s^2", "largest |a_w| (test)", "both", lambda w, s: w.peak, "extra.{stream}_peak"
    ),
    metrics.Metric(
        "seat_db",
        "dB",
        "SEAT in dB over a reference (test)",
        "pair",
        lambda res, s: 20.0 * math.log10(res.seat_value / s["seat_db_reference"]),
        "extra.seat_db",
        label="SEAT dB",
        settings=(REFERENCE,),
    ),
)


def register_extras():
    excitations.register(SquareWave)
    for m in EXTRA_METRICS:
        metrics.register(m)


def unregister_extras():
    excitations.unregister(SquareWave.name)
    for m in EXTRA_METRICS:
        metrics.unregister(m.name)


@pytest.fixture
def extras():
    register_extras()
    try:
        yield
    finally:
        unregister_extras()


def start_with_extras(module, *ros_args):
    """`module`'s main() in a process that registered the extras of this file first."""
    code = (
        f"import sys; sys.path.insert(0, {str(REPO / 'tests')!r}); import test_registries; "
        f"test_registries.register_extras(); from {module} import main; sys.exit(main())"
    )
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen(
        [PYTHON, "-c", code, "--ros-args", *ros_args], stdout=log, stderr=log, text=True
    )
    proc.log = log
    return proc


def diagnostics_probe(status_name):
    """A probe node recording the KeyValues of one /diagnostics status name."""
    from diagnostic_msgs.msg import DiagnosticArray
    from node_processes import GraphProbe

    probe = GraphProbe("probe_registries", "/seat", {"diag": []})

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name == status_name:
                probe._add("diag", {kv.key: kv.value for kv in status.values})

    probe.node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    probe.start()
    return probe


# ---------------------------------------------------------------- excitation registry


@pytest.mark.unit
def test_an_excitation_declared_here_reaches_the_run_settings_and_the_flags(extras, tmp_path):
    specs = simulation.run_settings()
    assert "square" in specs["excitation"].choices
    assert specs["excitation"].choices[:6] == excitations.EXCITATION_KINDS  # order kept
    assert specs["square_level_mps2"].kinds == ("square",)
    assert specs["frequency"].kinds == ("sine", "square")
    assert "square_level_mps2" in simulation.excitation_settings()
    square = {**simulation.default_settings(), "excitation": "square"}
    kwargs = {"level_mps2": 1.0, "frequency_hz": 2.0}
    assert simulation.excitation_arguments(square, 200.0) == ("square", kwargs)
    flags = cli_simulate.build_parser().format_help()
    assert "--square-level-mps2 MPS2" in flags and "square wave level (square)" in flags
    out = tmp_path / "square.json"
    args = ["--excitation", "square", "--square-level-mps2", "2.5", "--frequency", "3"]
    assert cli_simulate.main([*args, "--duration", "4", "--json", str(out), "--quiet"]) == 0
    summary = json.loads(out.read_text())
    assert summary["excitation"] == "square"
    assert summary["floor_rms_mps2"] == pytest.approx(2.5, rel=1e-12)
    bad = ["--excitation", "sine", "--square-level-mps2", "2", "--json", str(tmp_path / "x")]
    assert cli_simulate.main(bad) == 1  # does not apply to sine
    assert not (tmp_path / "x").exists()


@pytest.mark.unit
def test_a_kind_must_agree_with_the_others_on_a_shared_setting(extras):
    class Clash(SquareWave):
        name = "clash"
        run_settings = (SettingSpec("frequency", 2.0, "Hz", "other range", 0.5, 10.0),)

    with pytest.raises(ValueError, match=r"frequency.*unlike sine, square"):
        excitations.register(Clash)
    with pytest.raises(ValueError, match="registered already"):
        excitations.register(SquareWave)
    assert "clash" not in excitations.kinds()


@pytest.mark.ros
def test_an_excitation_declared_here_is_a_simulator_parameter(tmp_path):
    from node_processes import stop_node
    from rcl_interfaces.srv import DescribeParameters

    sim = start_with_extras(
        "seat_sim.simulator_node",
        "-p",
        "excitation:=square",
        "-p",
        "square_level_mps2:=2.0",
        "-p",
        "rate:=200.0",
    )
    probe = diagnostics_probe("/seat/simulator: simulator")
    try:
        req = DescribeParameters.Request(names=["square_level_mps2", "frequency"])
        found = probe.call(DescribeParameters, "/seat/simulator/describe_parameters", req, 60.0)
        level, freq = found.descriptors
        assert level.description == "square wave level (square) [m/s^2]"
        assert level.floating_point_range[0].to_value == 50.0
        assert "(sine, square)" in freq.description
        assert probe.wait_for(
            lambda d: any(
                v.get("excitation") == "square" and v.get("floor_rms_mps2") == "2.00000"
                for v in d["diag"]
            ),
            timeout=60.0,
        ), probe.snapshot()["diag"][-1:]
        refused = probe.set_double("square_level_mps2", 60.0, "simulator")
        assert not refused.successful and "square_level_mps2" in refused.reason
        assert probe.set_double("square_level_mps2", 3.0, "simulator").successful
        assert probe.wait_for(
            lambda d: any(v.get("floor_rms_mps2") == "3.00000" for v in d["diag"]),
            timeout=60.0,
        )
    finally:
        probe.close()
        rc, out = stop_node(sim)
    assert rc == 0, out


# ---------------------------------------------------------------- metric registry


@pytest.mark.ros  # reads a bag
def test_metrics_declared_here_reach_the_json_and_the_summary(tmp_path, capsys):
    plain, extra = tmp_path / "plain.json", tmp_path / "extra.json"
    assert cli_analyze_bag.main([str(BAG), "--json", str(plain), "--quiet"]) == 0
    register_extras()
    try:
        argv = [str(BAG), "--json", str(extra), "-p", "seat_db_reference=0.5"]
        assert cli_analyze_bag.main(argv) == 0
    finally:
        unregister_extras()
    before, after = json.loads(plain.read_text()), json.loads(extra.read_text())
    added = after.pop("extra")
    assert after.pop("settings")["seat_db_reference"] == 0.5
    before.pop("settings")
    assert after == before  # every other key and value as without the extra metrics
    assert set(added) == {"floor_peak", "seat_peak", "seat_db"}
    assert added["floor_peak"] > before["floor"]["aw"] * math.sqrt(2) * 0.99  # a sine's peak
    assert added["seat_db"] == pytest.approx(20 * math.log10(before["seat_value"] / 0.5))
    out = capsys.readouterr().out
    assert "SEAT dB" in out and f"{added['seat_db']:.4g} dB" in out and "peak floor" in out


@pytest.mark.unit
def test_a_metric_may_not_take_another_key():
    with pytest.raises(ValueError, match="registered already"):
        metrics.register(metrics.Metric("aw", "m/s^2", "again", "both", lambda w, s: 0.0))
    with pytest.raises(ValueError, match="JSON key"):
        metrics.register(metrics.Metric("aw2", "1", "x", "both", lambda w, s: 0.0, "{stream}.aw"))
    with pytest.raises(ValueError, match="signal"):
        metrics.register(metrics.Metric("x", "1", "x", "cushion", lambda w, s: 0.0))
    assert metrics.get("aw2") is None and metrics.get("x") is None


@pytest.mark.ros
def test_metrics_declared_here_reach_the_analyzer_diagnostics():
    from node_processes import start_node, stop_node
    from rcl_interfaces.srv import DescribeParameters

    analyzer = start_with_extras("seat_analysis.analyzer_node", "-p", "seat_db_reference:=0.5")
    sim = start_node(
        str(REPO / ".venv" / "bin" / "simulator"),
        "-p",
        "rate:=100.0",
        "-p",
        "excitation:=random",
    )
    probe = diagnostics_probe("/seat/analyzer: analyzer")
    try:
        req = DescribeParameters.Request(names=["seat_db_reference"])
        answer = probe.call(DescribeParameters, "/seat/analyzer/describe_parameters", req, 60.0)
        (ref,) = answer.descriptors
        assert ref.description == "SEAT of 0 dB (test) [1]"

        def finite(values):
            return all(
                values.get(k, "n/a") != "n/a" for k in ("seat_db", "floor_peak", "seat_value")
            )

        assert probe.wait_for(lambda d: any(finite(v) for v in d["diag"]), timeout=60.0)
        values = next(v for v in probe.snapshot()["diag"] if finite(v))
        assert float(values["floor_peak"]) > float(values["floor_aw"]) > 0
        expected = 20 * math.log10(float(values["seat_value"]) / 0.5)
        assert float(values["seat_db"]) == pytest.approx(expected, abs=1e-4)
    finally:
        probe.close()
        sim_rc, sim_out = stop_node(sim)
        rc, out = stop_node(analyzer)
    assert rc == 0, out
    assert sim_rc == 0, sim_out


# ---------------------------------------------------------------- errors name the settings


@pytest.mark.unit
@pytest.mark.parametrize(
    ("settings", "words", "not_words"),
    [
        (
            {"excitation": "random", "f_start": 10.0, "f_end": 5.0},
            "f_end (5 Hz) must be above f_start (10 Hz)",
            "f_high_hz",
        ),
        (
            {"excitation": "random", "f_end": 150.0, "rate": 200.0},
            "f_end = 150 Hz is not below the Nyquist frequency 100 Hz (rate = 200 Hz)",
            "f_high_hz",
        ),
        ({"excitation": "rms_sweep", "f_start": 120.0, "rate": 200.0}, "f_start = 120", "_hz"),
        ({"excitation": "sweep", "f_end": 120.0, "rate": 200.0}, "f_end = 120", "max(f0, f1)"),
        ({"excitation": "em", "em_class": "EM5", "rate": 60.0}, "needs rate >= 71.12", "fs"),
    ],
)
def test_excitation_errors_name_the_settings(settings, words, not_words):
    values = {**simulation.default_settings(), **settings}
    with pytest.raises(ValueError) as err:
        simulation.build_source(values, values["rate"])
    assert words in str(err.value) and not_words not in str(err.value)


@pytest.mark.ros  # writes a bag, runs simulate
def test_replay_errors_name_the_bag_and_topic(tmp_path):
    from seat_common import bag as bag_io

    bag = tmp_path / "nan_floor"
    with bag_io.BagWriter(str(bag)) as writer:  # a NaN the simulator never writes
        t = writer.typestore.types
        vec, header, stamp = (t[f"{p}/msg/{n}"] for p, n in _MSGS)
        writer.add_topic("/rig/accel", bag_io.ACCEL_STAMPED, "sensor_data")
        for k in range(200):
            z = math.nan if k == 50 else math.sin(k / 10.0)
            accel = t["geometry_msgs/msg/Accel"](
                linear=vec(x=0.0, y=0.0, z=z), angular=vec(x=0.0, y=0.0, z=0.0)
            )
            sec, nsec = divmod(k * 5_000_000, 1_000_000_000)
            msg = t[bag_io.ACCEL_STAMPED](
                header=header(stamp=stamp(sec=sec, nanosec=nsec), frame_id="rig"), accel=accel
            )
            writer.write("/rig/accel", k * 5_000_000, msg)
    settings = {
        **simulation.default_settings(),
        "excitation": "replay",
        "replay_bag": str(bag),
        "replay_topic": "/rig/accel",
    }
    with pytest.raises(ValueError) as err:
        simulation.build_source(settings, 200.0)
    text = str(err.value)
    assert "replay_topic '/rig/accel' in replay_bag" in text and "non-finite" in text
    assert "samples_mps2" not in text
    proc = subprocess.run(
        [sys.executable, "-m", "seat_sim.cli_simulate", "--excitation", "replay"]
        + ["--replay-bag", str(bag), "--replay-topic", "/rig/accel", "--duration", "1"],
        capture_output=True,
        text=True,
    )
    assert (
        proc.returncode == 1 and "replay_topic" in proc.stderr and "samples_mps2" not in proc.stderr
    )
