"""Fleet throughput: bag-hours analysed per wall second by analyze_fleet's engine at 1, 2
and 4 workers (embedded LocalCluster of worker processes), in one run.

The bags are written here: --bags bags of --minutes of a single-mass seat on random floor
input at --rate Hz (two Imu topics). Each worker count gets a fresh cluster; its start-up is
printed apart, the throughput is the wall time of the per-bag tasks (engine.run, best of
--repeat). The tables of every worker count are checked to be identical.

    .venv/bin/python bench/bench_fleet.py [--bags 8] [--minutes 10] [--rate 200]
        [--workers 1 2 4] [--repeat 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.signal

FLOOR, SEAT = "/seat/floor/imu", "/seat/cushion/imu"


def write_bag(path: Path, minutes: float, rate: float, seed: int) -> None:
    from seat_common import bag as bag_io

    n = int(minutes * 60 * rate)
    rng = np.random.default_rng(seed)
    b, a = scipy.signal.butter(4, [0.5, min(20.0, 0.4 * rate)], "bandpass", fs=rate)
    floor = scipy.signal.lfilter(b, a, rng.standard_normal(n))
    w, zeta = 2 * np.pi * (1.4 + 0.05 * seed), 0.3
    num, den, _ = scipy.signal.cont2discrete(
        ([2 * zeta * w, w * w], [1, 2 * zeta * w, w * w]), 1 / rate, "bilinear"
    )
    seat = scipy.signal.lfilter(np.ravel(num), den, floor)
    stamps = np.arange(n, dtype=np.int64) * int(round(1e9 / rate))
    with bag_io.BagWriter(path) as bag:
        bag.set_custom_data("vehicle", f"V{seed % 3}")
        bag.write_imu_series(FLOOR, stamps, floor, "floor_imu_link")
        bag.write_imu_series(SEAT, stamps, seat, "cushion_imu_link")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bags", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()

    from seat_analysis import analysis
    from seat_analysis.fleet import engine, table
    from seat_common.dask_cluster import dask_client

    with tempfile.TemporaryDirectory(prefix="bench_fleet.") as tmp:
        t0 = time.perf_counter()
        bags = [Path(tmp) / f"bag{i:02d}" for i in range(args.bags)]
        for i, p in enumerate(bags):
            write_bag(p, args.minutes, args.rate, i)
        size = sum(f.stat().st_size for p in bags for f in p.iterdir())
        hours = args.bags * args.minutes / 60.0
        print(
            f"{args.bags} bags of {args.minutes:g} min at {args.rate:g} Hz ({hours:.2f} "
            f"bag-hours, {size / 1e6:.0f} MB) written in {time.perf_counter() - t0:.1f} s"
        )
        settings = analysis.check_settings({})
        topics = {"floor_topic": FLOOR, "seat_topic": SEAT, "axis": "z", "excitation_topic": None}
        tables, rates = {}, {}
        for n in args.workers:
            t0 = time.perf_counter()
            with dask_client(None, n) as client:
                start = time.perf_counter() - t0
                best = np.inf
                for _ in range(max(1, args.repeat)):
                    t1 = time.perf_counter()
                    rows = engine.run(client, bags, settings, topics)
                    best = min(best, time.perf_counter() - t1)
            bad = [r["error"] for r in rows if r["error"]]
            if bad:
                sys.exit(f"bench: a bag failed: {bad[0]}")
            for r, p in zip(rows, bags, strict=True):
                r["bag"] = p.name
            tables[n] = table.build_table(rows).to_pylist()
            rates[n] = hours / best
            print(
                f"  {n} worker(s): {rates[n]:7.2f} bag-hours per wall second "
                f"({best:.2f} s for the bags; cluster start {start:.1f} s)"
            )
        first = args.workers[0]
        for n in args.workers[1:]:
            print(f"  ratio {n} / {first} workers: {rates[n] / rates[first]:.2f}")
        same = all(tables[n] == tables[first] for n in args.workers)
        print(f"  tables identical at every worker count: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
