"""analyze_bag wall time against a plain rosbags read of the same bag, and the reader's speed.

The baseline is what any script has to do at least: rosbags' AnyReader iterating the two
Imu topics and deserialising every message (header stamp + linear_acceleration.z into lists).
Timed as fresh processes (interpreter start and imports included), alternating, best of
--repeat: the baseline, ``analyze_bag --json`` (target: <= 0.15 x the baseline), and the read
alone (seat_common.bag.read_series of what analyze_bag reads). Then the reader's MB/s against
a ``cat`` of the file, and, in this process, the shares of reading, analysing
(analysis.analyze_records) and writing the outputs.

    .venv/bin/python bench/bench_analyze_bag.py [--bag BAG] [--minutes 10] [--rate 1000]
        [--repeat 3] [--plot]

Without --bag a rig sweep of --minutes at --rate Hz is simulated into a temporary directory
(about 20 s for 10 min at 1 kHz) and deleted afterwards.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

VENV_BIN = Path(sys.executable).parent
FLOOR, SEAT, FREQ = "/seat/floor/imu", "/seat/cushion/imu", "/seat/excitation/frequency"

BASELINE = f"""
import sys
from pathlib import Path
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
topics = ({FLOOR!r}, {SEAT!r})
out = {{t: [] for t in topics}}
with AnyReader([Path(sys.argv[1])], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
    conns = [c for c in r.connections if c.topic in topics]
    for conn, _, raw in r.messages(connections=conns):
        msg = r.deserialize(raw, conn.msgtype)
        out[conn.topic].append((msg.header.stamp.sec, msg.header.stamp.nanosec,
                                msg.linear_acceleration.z))
print(sum(len(v) for v in out.values()))
"""


READ_ONLY = f"""
import sys
from seat_common import bag
s = bag.read_series(sys.argv[1], ({FLOOR!r}, {SEAT!r}), "z", ({FREQ!r},) if sys.argv[2] else ())
print(sum(len(s[t]) for t in ({FLOOR!r}, {SEAT!r})))
"""


def timed(cmd: list[str], **kw) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"bench: {' '.join(cmd[:2])} failed: {proc.stderr.strip()}")
    return dt, proc.stdout


def breakdown(bag: str, out_dir: Path, plot: bool) -> dict:
    """In-process phases of what analyze_bag does (same calls as cli_analyze_bag.run)."""
    from seat_analysis import analysis, cli_analyze_bag
    from seat_common import bag as bag_io

    t = {}
    t0 = time.perf_counter()
    with bag_io.open_bag(bag) as b:  # for comparison: one topic per pass over the bag
        b.read_acceleration(FLOOR)
        b.read_acceleration(SEAT)
        if FREQ in b.topics:
            b.read_float64(FREQ)
    per_topic = time.perf_counter() - t0
    t0 = time.perf_counter()
    data = cli_analyze_bag.read_bag(bag, FLOOR, SEAT)  # what analyze_bag does: one pass
    t["read (one pass)"] = time.perf_counter() - t0
    print(
        f"  reading the 2-3 topics in one pass / one pass per topic: "
        f"{t['read (one pass)'] / per_topic:.2f} ({t['read (one pass)']:.2f} s / "
        f"{per_topic:.2f} s)"
    )
    size = sum(p.stat().st_size for p in Path(bag).rglob("*") if p.is_file())
    reads = [t["read (one pass)"]]
    for _ in range(2):
        t0 = time.perf_counter()
        cli_analyze_bag.read_bag(bag, FLOOR, SEAT)
        reads.append(time.perf_counter() - t0)
    cats = [
        timed(["sh", "-c", 'cat "$@" > /dev/null', "cat", *map(str, Path(bag).rglob("*.*"))])[0]
        for _ in range(3)
    ]
    read_mbs, cat_mbs = size / min(reads) / 1e6, size / min(cats) / 1e6
    print(
        f"  reader (in process, page cache warm): {read_mbs:.0f} MB/s; cat of the files: "
        f"{cat_mbs:.0f} MB/s; reader / cat {read_mbs / cat_mbs:.2f}"
    )
    floor, seat, freq = data.floor, data.seat, data.excitation_frequency
    settings = analysis.check_settings({})
    t0 = time.perf_counter()
    res = analysis.analyze_records(
        floor.stamp_s, floor.value, seat.stamp_s, seat.value, settings, freq
    )
    t["analysis"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    doc = cli_analyze_bag.result_json(res, data, settings, bag)
    (out_dir / "in_process.json").write_text(json.dumps(doc, indent=2, allow_nan=False))
    t["write json"] = time.perf_counter() - t0
    if plot:
        from seat_analysis import plots

        t0 = time.perf_counter()
        hist = plots.weighted_histories(
            floor.stamp_s, floor.value, seat.stamp_s, seat.value, settings
        )
        plots.save_png(plots.analysis_figure(res, settings, hist), out_dir / "in_process.png")
        t["plot"] = time.perf_counter() - t0
    return t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bag", help="existing bag with /seat/floor/imu and /seat/cushion/imu")
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plot", action="store_true", help="also time analyze_bag --plot")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_analyze_bag.") as tmp:
        tmp = Path(tmp)
        bag = args.bag
        if bag is None:
            bag = str(tmp / "bag")
            print(
                f"simulating a {args.minutes:g} min rig sweep at {args.rate:g} Hz ...", flush=True
            )
            dt, _ = timed(
                [
                    str(VENV_BIN / "simulate"),
                    "--excitation",
                    "rms_sweep",
                    "--duration",
                    str(args.minutes * 60),
                    "--rate",
                    str(args.rate),
                    "--output",
                    bag,
                    "--quiet",
                ]
            )
            print(f"  simulate: {dt:.1f} s")
        size = sum(p.stat().st_size for p in Path(bag).rglob("*") if p.is_file())
        print(f"bag {bag}: {size / 1e6:.0f} MB")

        from seat_common import bag as bag_io

        with bag_io.open_bag(bag) as b:
            has_freq = "1" if b.topics.get(FREQ) == bag_io.FLOAT64 else ""
        cmd_base = [sys.executable, "-c", BASELINE, bag]
        cmd_json = [str(VENV_BIN / "analyze_bag"), bag, "--json", str(tmp / "r.json"), "--quiet"]
        cmd_read = [sys.executable, "-c", READ_ONLY, bag, has_freq]
        cmd_all = cmd_json + ["--csv", str(tmp / "r.csv"), "--plot", str(tmp / "r.png")]
        base, ours, read, ours_all = [], [], [], []
        for _ in range(max(1, args.repeat)):
            base.append(timed(cmd_base)[0])
            ours.append(timed(cmd_json)[0])
            read.append(timed(cmd_read)[0])
            if args.plot:
                ours_all.append(timed(cmd_all)[0])
        b, o, r = min(base), min(ours), min(read)
        runs = lambda xs: ", ".join(f"{x:.2f}" for x in xs)  # noqa: E731
        print(f"baseline (AnyReader + deserialize, 2 Imu topics): {b:6.2f} s  (runs: {runs(base)})")
        print(f"analyze_bag --json:                               {o:6.2f} s  (runs: {runs(ours)})")
        print(f"read only (seat_common.bag, fresh process):       {r:6.2f} s  (runs: {runs(read)})")
        print(f"ratio analyze_bag / baseline: {o / b:.3f}  (target <= 0.15)")
        print(f"ratio read only / baseline:   {r / b:.3f}")
        if args.plot:
            a = min(ours_all)
            print(
                f"analyze_bag --json --csv --plot:                  {a:6.2f} s  ratio {a / b:.2f}"
            )
        doc = json.loads((tmp / "r.json").read_text())
        print(
            f"result: resonance {doc['resonance_frequency_hz']:.4f} Hz, peak TR "
            f"{doc['peak_transmissibility']:.4f}, SEAT {doc['seat_value']:.4f}, "
            f"{doc['samples']} samples, method {doc['method']}"
        )

        t = breakdown(bag, tmp, args.plot)
        total = sum(t.values())
        print(
            f"  analysis share of analyze_bag's wall time: {t['analysis'] / o:.2f}; "
            f"reading {t['read (one pass)'] / o:.2f}"
        )
        read = t["read (one pass)"]
        print(f"in-process breakdown ({total:.2f} s):")
        for k, v in t.items():
            print(f"  {k:16s} {v:6.2f} s  {100 * v / total:5.1f} %")
        print(
            f"  reading {100 * read / total:.0f} %, analysis "
            f"{100 * t['analysis'] / total:.0f} %, outputs "
            f"{100 * (total - read - t['analysis']) / total:.0f} %"
        )
        startup = o - (t["read (one pass)"] + t["analysis"] + t["write json"])
        print(f"  (interpreter start + imports of analyze_bag, by difference: {startup:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
