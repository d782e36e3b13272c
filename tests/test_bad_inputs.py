"""Bad inputs and faults, one row per case: what goes in, what must come out (issue 12).

Each row names the input and the contract: the status level and a reason in its words, or
the exit status, a one-line error and no file left. Sections: the analysis core (unit), the
executables as a user runs them (ros: bags and processes), the live nodes (ros).
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seat_analysis import analysis
from seat_sim import excitations, model
from seat_sim.params import SeatParams

G = 9.80665
FS = 500.0
BIN = Path(sys.executable).parent
LINEAR = SeatParams(friction="equivalent")  # a linear seat: one resonance to compare


def _records(seconds: float = 120.0, seed: int = 3):
    """(stamps [s], floor, seat) of a random run through the default seat, gravity added."""
    floor, _ = excitations.BandLimitedRandom(FS, 0.5, 20.0, 1.0, seed=seed).generate(
        int(seconds * FS)
    )
    seat = model.simulate(LINEAR, floor, FS).cushion_acceleration
    t = 100.0 + np.arange(floor.size) / FS
    return t, floor + G, seat + G


def _assess(tf, vf, ts, vs, per_sample: bool = False):
    a = analysis.SeatAnalysis()
    if per_sample:  # the live node's intake: one sample at a time, in arrival order
        for stream, t, v in (("floor", tf, vf), ("seat", ts, vs)):
            for x, y in zip(t.tolist(), v.tolist(), strict=True):
                a.push_sample(stream, x, y)
    else:
        a.push("floor", tf, vf)
        a.push("seat", ts, vs)
    a.process(final=True)
    res = a.result()
    level, message, found = a.assess(res)
    return res, level, message, found


# ----------------------------------------------------------------- inputs of the core


def clean():
    t, f, s = _records()
    return t, f, t, s


def jump_back():  # the clock steps back 5 s mid-record
    t, f, s = _records()
    t = t.copy()
    t[t.size // 2 :] -= 5.0
    return t, f, t, s


def zero_stamps():
    t, f, s = _records()
    return np.zeros_like(t), f, t, s


def nan_floor():
    t, f, s = _records()
    return t, np.full_like(f, np.nan), t, s


def two_publishers():  # a second, softer seat publishes on the seat topic, 0.3 period later
    t, f, s = _records()
    floor, _ = excitations.BandLimitedRandom(FS, 0.5, 20.0, 1.0, seed=3).generate(t.size)
    other = model.simulate(LINEAR.replace(K1=25000.0), floor, FS).cushion_acceleration + G
    ts = np.concatenate([t, t + 0.3 / FS])
    order = np.argsort(ts, kind="stable")
    return t, f, ts[order], np.concatenate([s, other])[order]


def burst_loss():  # 40 floor samples lost in transport, one here and there
    t, f, s = _records()
    keep = np.ones(t.size, bool)
    keep[20000:28000:200] = False
    return t[keep], f[keep], t, s


def nan_second_in_30s():  # no 20 s stretch without a gap: no complete spectral segment
    t, f, s = _records(30.0)
    f = f.copy()
    f[7000:7500] = np.nan
    return t, f, t, s


def half_nan():
    t, f, s = _records()
    f = f.copy()
    f[::2] = np.nan
    return t, f, t, s


def jittery_clock():  # one source, stamps jittered by +-5 % of a period: not two publishers
    t, f, s = _records()
    rng = np.random.default_rng(1)
    tj = t + rng.uniform(-0.05, 0.05, t.size) / FS
    return tj, f, t, s


CORE_CASES = [
    # name, input, level, words in the message, counter -> value per stream
    ("clean", clean, "OK", "TR ", {}),
    ("jump_back", jump_back, "WARN", "1 backward stamp jump", {"stamp_jumps": 1}),
    ("zero_stamps", zero_stamps, "ERROR", "duplicate stamps", {}),
    ("nan_floor", nan_floor, "ERROR", "NaN or out of range", {}),
    ("two_publishers", two_publishers, "WARN", "two publishers on one topic", {}),
    ("burst_loss", burst_loss, "WARN", "40 floor samples missing", {"missing_samples": 40}),
    ("nan_second_in_30s", nan_second_in_30s, "WARN", "500 of 15000 floor samples rejected", {}),
    ("half_nan", half_nan, "WARN", "30000 of 60000 floor samples rejected", {}),
    ("jittery_clock", jittery_clock, "OK", "TR ", {}),
]


@pytest.mark.unit
@pytest.mark.parametrize("name,make,level,words,counts", CORE_CASES, ids=[c[0] for c in CORE_CASES])
def test_core_reports_every_doubtful_input(name, make, level, words, counts):
    res, got, message, found = _assess(*make())
    assert got == level, message
    assert words in message
    if got == "WARN":
        assert found and "; ".join(found) in message
    for key, want in counts.items():
        assert res.counters[key]["floor"] == want
    if name == "nan_second_in_30s":  # no null spectrum: no spectrum at all
        assert res.spectrum is None and not np.isfinite(res.resonance_frequency_hz)
    if name == "jump_back":  # the jump breaks the segment instead of splicing it in
        clean_res = _assess(*clean())[0]
        assert res.counters["segments"] == clean_res.counters["segments"] + 1
        assert abs(res.resonance_frequency_hz - clean_res.resonance_frequency_hz) < 0.05
    if name == "two_publishers":
        assert res.counters["interleaved_stamps"] == {"floor": False, "seat": True}


@pytest.mark.unit
@pytest.mark.parametrize("make", [jump_back, burst_loss], ids=["jump_back", "burst_loss"])
def test_live_intake_counts_like_whole_records(make):
    """push_sample (the node) and push (analyze_bag) count jumps and losses alike."""
    whole = _assess(*make())
    live = _assess(*make(), per_sample=True)
    for key in ("stamp_jumps", "missing_samples", "rejected_out_of_order", "segments"):
        assert live[0].counters[key] == whole[0].counters[key], key
    assert live[1:3] == whole[1:3]
    assert live[0].peak_transmissibility == pytest.approx(whole[0].peak_transmissibility)


@pytest.mark.unit
def test_jump_back_split_across_batches_is_one_jump():
    tf, vf, ts, vs = jump_back()
    a = analysis.SeatAnalysis()
    cut = tf.size // 2 + 3  # two samples of the jump in one batch, the rest in the next
    for lo, hi in ((0, cut), (cut, cut + 1), (cut + 1, tf.size)):
        a.push("floor", tf[lo:hi], vf[lo:hi])
        a.push("seat", ts[lo:hi], vs[lo:hi])
        a.process()
    a.process(final=True)
    assert a.counters["stamp_jumps"] == {"floor": 1, "seat": 1}


# ----------------------------------------------------------------- simulator settings


@pytest.mark.unit
@pytest.mark.parametrize(
    "rate,tick,ok",
    [(2000.0, 1.0, False), (2000.0, 0.25, True), (2000.0, 0.26, False), (500.0, 1.0, True)],
)
def test_simulator_refuses_ticks_beyond_the_history_depth(rate, tick, ok):
    from seat_sim import simulation

    if ok:
        simulation.check_tick(rate, tick)
    else:
        with pytest.raises(ValueError, match=r"tick_period .* at most 500 fit"):
            simulation.check_tick(rate, tick)


# ----------------------------------------------------------------- the executables

FLOOR, SEAT = "/seat/floor/imu", "/seat/cushion/imu"


def _write_bag(path: Path, tf, vf, ts, vs) -> Path:
    """Imu messages with these header stamps, logged in arrival order (log time increasing,
    as a recorder receives them, whatever the stamps do).
    """
    from seat_common import bag as bag_io

    with bag_io.BagWriter(path) as bag:
        for topic, t, v, frame in ((FLOOR, tf, vf, "floor"), (SEAT, ts, vs, "seat")):
            stamps = np.round(np.asarray(t) * 1e9).astype(np.int64)
            bag.add_topic(topic, bag_io.IMU, bag_io.sensor_data_qos(100))
            runs = np.flatnonzero(np.diff(stamps) < 0) + 1  # the stamps go back here
            arrival = 10**11 + np.arange(stamps.size, dtype=np.int64) * 10**6
            v = np.asarray(v, float)
            bad = ~np.isfinite(v)  # the writer refuses NaN: a sentinel, patched to NaN
            for lo, hi in zip(np.r_[0, runs], np.r_[runs, stamps.size], strict=True):
                values = np.where(bad[lo:hi], _SENTINEL, v[lo:hi]) - G
                records = bag_io.imu_records(stamps[lo:hi], values, frame)
                logged = [
                    (int(a), bytes(data).replace(_SENTINEL_CDR, _NAN_CDR) if nan else data)
                    for a, (_, data), nan in zip(arrival[lo:hi], records, bad[lo:hi])
                ]
                bag.write_records(topic, logged)
    return path


_SENTINEL = 123.456789
_SENTINEL_CDR = struct.pack("<d", _SENTINEL)
_NAN_CDR = struct.pack("<d", float("nan"))


def _damaged_copy(src: Path, dst: Path, how: str) -> Path:
    dst.mkdir()
    (dst / "metadata.yaml").write_bytes((src / "metadata.yaml").read_bytes())
    (mcap,) = src.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    if how == "truncated":
        data = data[: len(data) // 2]
    else:  # one flipped byte inside a compressed chunk
        data[len(data) // 3] ^= 0xFF
    (dst / mcap.name).write_bytes(bytes(data))
    return dst


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """Bags and tables the rows read: a simulated run and hand-made faults."""
    root = tmp_path_factory.mktemp("inputs")
    made = {"root": root}
    clean_bag = root / "clean"
    proc = subprocess.run(
        [BIN / "simulate", "--excitation", "random", "--duration", "40", "--rate", "200",
         "--output", clean_bag, "--quiet"],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    made["clean"] = clean_bag
    for name, make in (
        ("jump_back", jump_back),
        ("nan_floor", nan_floor),
        ("zero_stamps", zero_stamps),
        ("nan_second_in_30s", nan_second_in_30s),
        ("two_publishers", two_publishers),
    ):
        made[name] = _write_bag(root / name, *make())
    made["flipped"] = _damaged_copy(clean_bag, root / "flipped", "flipped")
    made["truncated"] = _damaged_copy(clean_bag, root / "truncated", "truncated")
    table = (Path(model.__file__).parent.parent / "config" / "paper_table1.csv").read_text()
    (root / "table_1e9.csv").write_text(table + "1e9,1.0\n")
    (root / "table_twice.csv").write_text(table + "2,1.3\n")
    (root / "params.yaml").write_text("simulator:\n  ros__parameters:\n    K1: 4.0e4\n")
    (root / "params_twice.yaml").write_text(
        "simulator:\n  ros__parameters:\n    K1: 4.0e4\n    C1: 900.0\n    K1: 5.0e4\n"
    )
    made["table"] = Path(model.__file__).parent.parent / "config" / "paper_table1.csv"
    made["mcap"] = next(clean_bag.glob("*.mcap"))
    return made


@pytest.mark.ros
@pytest.mark.parametrize(
    "name",
    ["clean", "jump_back", "nan_floor", "zero_stamps", "nan_second_in_30s", "two_publishers"],
)
def test_bad_input_bags_read_bit_identical_to_full_deserialisation(name, bags):
    """The bulk reader gives what rosbags' full deserialisation gives on the bad-input bags
    too (stamps that go back or repeat, NaN payloads, two publishers on one topic).
    """
    from test_bag_integrity import assert_same_as_reference

    for topic in (FLOOR, SEAT):
        assert_same_as_reference(bags[name], topic)


def _tree(*roots: Path) -> dict:
    """path -> (size, mtime) of every file under roots: what a failed run must leave alone."""
    out = {}
    for root in roots:
        for p in sorted(root.rglob("*")):
            st = p.lstat()
            out[str(p)] = (st.st_size, st.st_mtime_ns)
    return out


# name, argv ({w} the work directory, {name} an input of `bags`), exit status, words of the
# error (one line on stderr) or, for 0, of the JSON's status and warnings
CLI_CASES = [
    ("simulate_endless", "simulate --excitation random --duration 1e12 --json {w}/a.json",
     1, "one run takes at most 1e+09"),
    ("simulate_output_is_json", "simulate --duration 5 --output {w}/X --json {w}/X",
     1, "name the same file"),
    ("simulate_json_into_replayed_bag",
     "simulate --excitation replay --replay-bag {clean} --duration 2 --json {mcap}",
     1, "would overwrite the input"),
    ("simulate_band_backwards", "simulate --excitation random --f-start 20 --f-end 1 "
     "--duration 5 --json {w}/a.json", 1, "must be above f_start"),
    ("simulate_params_file_exponent", "simulate --params-file {root}/params.yaml --duration 2 "
     "--json {w}/a.json", 0, ""),
    ("simulate_params_file_key_twice", "simulate --params-file {root}/params_twice.yaml "
     "--duration 2 --json {w}/a.json", 1, "duplicate key 'K1' (line 5)"),
    ("demo_rate", "demo --rate 1e7 --output {w}/demo", 2, "--rate: rate = 1e+07 Hz is above"),
    ("demo_speed_negative", "demo --speed -1 --output {w}/demo",
     2, "--speed: speed_factor = -1 is below its minimum 0.01"),
    ("demo_optimize_timeout", "demo --optimize-timeout -1 --output {w}/demo",
     2, "--optimize-timeout must be a positive"),
    ("bringup_duration_nan", "bringup {w}/suite.yaml --duration nan", 2,
     "--duration: must be >= 0, got nan"),
    ("play_timing_json_unwritable", "play_bag {clean} --timing-json /proc/x/t.json",
     1, "cannot create directory '/proc/x'"),
    ("play_flipped_byte", "play_bag {flipped}", 1, "corrupt"),
    ("play_truncated", "play_bag {truncated}", 1, "record_bag --reindex"),
    ("analyze_json_into_bag", "analyze_bag {clean} --json {mcap}", 1, "would overwrite"),
    ("analyze_flipped_byte", "analyze_bag {flipped} --json {w}/r.json", 1, "corrupt"),
    ("analyze_nan_floor", "analyze_bag {nan_floor} --json {w}/r.json",
     1, "60000 of 60000 floor samples rejected (60000 NaN or out of range)"),
    ("analyze_zero_stamps", "analyze_bag {zero_stamps} --json {w}/r.json",
     1, "(59999 duplicate stamps): the rate cannot be detected"),
    ("analyze_no_complete_segment", "analyze_bag {nan_second_in_30s} --json {w}/r.json",
     1, "no continuous stretch of 20 s"),
    ("analyze_jump_back", "analyze_bag {jump_back} --json {w}/r.json",
     0, "WARN|backward stamp jump"),
    ("analyze_two_publishers", "analyze_bag {two_publishers} --json {w}/r.json",
     0, "WARN|two publishers on one topic"),
    ("analyze_clean", "analyze_bag {clean} --json {w}/r.json", 0, "OK|"),
    ("calibrate_row_at_1e9_hz", "calibrate {root}/table_1e9.csv -o {w}/p.yaml",
     1, "frequency_hz 1e+09 is above 100 Hz"),
    ("calibrate_row_twice", "calibrate {root}/table_twice.csv -o {w}/p.yaml",
     1, "frequency_hz 2 appears twice"),
    ("calibrate_bound_overflow", "calibrate {table} --bound K1=-1e9:1e12 -o {w}/p.yaml",
     1, "K1 = -1e+09 N/m is below its minimum 1000"),
    ("calibrate_unknown_bound", "calibrate {table} --bound Kx=1:2 -o {w}/p.yaml",
     1, "unknown seat parameter 'Kx'"),
    ("calibrate_rms_nan", "calibrate {table} --rms nan -o {w}/p.yaml",
     2, "argument --rms: must be > 0, got nan"),
    ("calibrate_amplitude_inf", "calibrate {table} --amplitude-mm inf -o {w}/p.yaml",
     2, "argument --amplitude-mm: must be > 0, got inf"),
    ("calibrate_seed_negative", "calibrate {table} --seed -1 -o {w}/p.yaml",
     2, "argument --seed: must be >= 0, got -1"),
]  # fmt: skip


@pytest.mark.ros
@pytest.mark.parametrize("name,argv,rc,words", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_executables_refuse_or_warn(name, argv, rc, words, bags, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    names = {k: str(v) for k, v in bags.items()}
    args = argv.format(w=work, **names).split()
    before = _tree(bags["root"])
    proc = subprocess.run(
        [BIN / args[0], *args[1:]], capture_output=True, text=True, timeout=300, cwd=work
    )
    assert proc.returncode == rc, (proc.returncode, proc.stderr[-2000:])
    assert _tree(bags["root"]) == before  # no input touched
    if rc:
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"{args[0]}: error: "), proc.stderr
        assert words in lines[0]
        assert "Traceback" not in proc.stderr
        assert list(work.rglob("*")) == []  # nothing partial left
        return
    if "analyze_bag" in args[0]:
        doc = json.loads((work / "r.json").read_text())
        status, _, warning = words.partition("|")
        assert doc["status"] == status, doc["warnings"]
        assert isinstance(doc["warnings"], list)
        if warning:
            assert any(warning in w for w in doc["warnings"]), doc["warnings"]
        else:
            assert doc["warnings"] == []


@pytest.mark.ros
def test_calibrate_writes_its_outputs_like_the_other_tools(bags, tmp_path):
    """0644 under umask 022, as simulate and analyze_bag write theirs."""
    out = tmp_path / "p.yaml"
    proc = subprocess.run(
        [BIN / "calibrate", bags["table"], "-o", out, "--json", tmp_path / "p.json",
         "--starts", "1"],
        capture_output=True, text=True, timeout=300,
        preexec_fn=lambda: os.umask(0o022),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for path in (out, tmp_path / "p.json"):
        assert path.stat().st_mode & 0o777 == 0o644


# ----------------------------------------------------------------- the live nodes


@pytest.mark.ros
def test_simulator_refuses_a_tick_it_would_have_to_drop_samples_of(tmp_path):
    """rate 2000 x tick_period 1.0 would need 2000-sample batches (history depth 1000): the
    node refuses to start, with the reason, instead of dropping 80 % of the samples.
    """
    proc = subprocess.run(
        [BIN / "simulator", "--ros-args", "-r", "__ns:=/bad_tick", "-p", "rate:=2000.0",
         "-p", "tick_period:=1.0"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "tick_period 1 s at rate 2000 Hz" in text and "at most 500 fit" in text, text
    assert "Traceback" not in text


class _DiagProbe:
    """/diagnostics of one analyzer (its namespace), from a node spun in a thread."""

    def __init__(self, ns: str):
        import threading

        from background_node import BackgroundNode
        from diagnostic_msgs.msg import DiagnosticArray

        self.ns, self.lock, self.seen = ns, threading.Lock(), []
        self.bg = BackgroundNode(f"bad_inputs_probe_{ns.strip('/')}")
        self.bg.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, 50)
        self.bg.start()

    def _on(self, msg):
        for s in msg.status:
            if s.name == f"{self.ns}/analyzer: analyzer":
                with self.lock:
                    self.seen.append((int.from_bytes(s.level, "little"), s.message))

    def wait(self, predicate, timeout: float, what: str):
        from waiting import wait_until

        def found():
            with self.lock:
                return next((x for x in reversed(self.seen) if predicate(*x)), None)

        return wait_until(found, timeout, lambda: f"{what}; last: {self.seen[-1:]}")


@pytest.fixture
def live_analyzer():
    """An analyzer in a namespace of its own; yields (namespace, probe)."""
    from node_processes import start_node, stop_node

    ns = f"/bad{os.getpid() % 10000}"
    proc = start_node(BIN / "analyzer", "-r", f"__ns:={ns}", "-p", "stale_timeout_s:=3.0")
    probe = _DiagProbe(ns)
    try:
        yield ns, probe
    finally:
        probe.bg.close()
        rc, out = stop_node(proc)
        assert rc == 0, out


def _play(bag: Path, ns: str) -> subprocess.Popen:
    remaps = [f"{t}:={ns}{t[len('/seat') :]}" for t in (FLOOR, SEAT)]
    argv = [BIN / "play_bag", bag, "--topics", FLOOR, SEAT, "--wait-for-subscribers", "30"]
    for r in remaps:
        argv += ["--remap", r]
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(2)
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


LIVE_CASES = [
    # name, bags played at once, level (2 ERROR, 1 WARN), words of the status
    # the first seconds say "N of M floor samples rejected", later "every sample on
    # <floor topic> (floor stream) rejected for T s": a loaded probe may see only the later
    ("every_floor_sample_nan", ["nan_floor"], 2, ("floor", "rejected")),
    ("two_publishers_on_each_topic", ["clean", "clean"], 1, ("samples of several publishers",)),
]


@pytest.mark.ros
@pytest.mark.parametrize("name,played,level,words", LIVE_CASES, ids=[c[0] for c in LIVE_CASES])
def test_live_analyzer_never_says_ok_about_bad_input(name, played, level, words, bags,
                                                     live_analyzer):  # fmt: skip
    ns, probe = live_analyzer
    procs = [_play(bags[b], ns) for b in played]
    try:
        _, _message = probe.wait(
            lambda lv, m: lv == level and all(w in m for w in words),
            90.0,
            f"level {level} with {words}",
        )
        assert not any(lv == 0 and "rejected" in m for lv, m in probe.seen)
    finally:
        _stop(procs)
