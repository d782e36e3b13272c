"""Surrogate benchmark: what each pipeline's surrogate predicts and what NSGA-II makes of it,
measured in one run, over --seeds seeds (0 .. N-1).

1. Per pipeline: `paper_published` (GA-BP as the paper trains it: linear inputs, outputs and
   output layer, one network, no decay), `paper` (GA-BP with the safeguards, the default)
   and `improved` (GP + infill): the hypervolume ratio to the reference front (NSGA-II on
   the exact model, 500 x 1000), the selected design's prediction error per output, the
   verified front's size, the lowest value predicted anywhere on the predicted front, R^2
   on the training samples next to CV, hold-out (mean over the accuracy runs) and the
   optimised model's own hold-out, the WARNs and the run time.
2. The true front (the reference), and the paper's Table 5 optimum against the default
   seat in every friction mode (TR, f, whether the default seat dominates it).

    .venv/bin/python bench/bench_surrogates.py [--seeds 5] [--problem paper] [--skip-judge]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from seat_optimizer import pipeline as pl
from seat_optimizer.presets import PRESETS
from seat_optimizer.problems.seat_model import SeatObjectives
from seat_optimizer.space import design_of
from seat_sim.params import SeatParams

TABLES = Path(__file__).resolve().parents[1] / "ros_ws/src/seat_sim/config/paper_tables.json"
PIPELINES = ("paper_published", "paper", "improved")


def run_one(preset: str, seed: int, problem: str, accuracy_seeds: int) -> dict:
    over = {**PRESETS[preset], "seed": seed, "problem": problem}
    over.update(accuracy_seeds=accuracy_seeds, reference_front=True)
    try:
        cfg = pl.OptimizerConfig.from_mapping(over)
    except ValueError:  # no vectorised true model: no reference front
        cfg = pl.OptimizerConfig.from_mapping({**over, "reference_front": False})
    t0 = time.perf_counter()
    res = pl.run_optimization(cfg)
    res["_wall_s"] = time.perf_counter() - t0
    return res


def row_of(res: dict) -> dict:
    names = list(res["surrogate"]["r2"])
    hv = res["hypervolume"]
    sel = res["selected"] or {}
    P = np.array([[r[n] for n in names] for r in res["predicted_front"]], float)
    return {
        "hv_ratio": hv.get("ratio", float("nan")),
        "err": {n: (sel.get("relative_error_pct") or {}).get(n, float("nan")) for n in names},
        "front": len(res["pareto_front"]),
        "min_pred": dict(zip(names, P.min(axis=0))) if len(P) else {},
        "r2": res["surrogate"]["r2"],
        "warnings": len(res["warnings"]),
        "time_s": res["timing_s"]["total"] - res["timing_s"].get("reference", 0.0),
    }


def fmt_r2(v) -> str:
    return "  -  " if v is None else f"{v:5.2f}"


def pipelines(args) -> None:
    print(f"\n== 1. pipelines on problem {args.problem!r}, seeds 0..{args.seeds - 1}")
    for name in PIPELINES:
        rows = [
            row_of(run_one(name, s, args.problem, args.accuracy_seeds)) for s in range(args.seeds)
        ]
        names = list(rows[0]["err"])
        hv = np.array([r["hv_ratio"] for r in rows], float)
        print(
            f"  {name}: HV ratio mean {np.nanmean(hv):.4f} min {np.nanmin(hv):.4f}; "
            + "; ".join(
                f"selected error {n} mean {np.mean([r['err'][n] for r in rows]):.2f} % "
                f"max {np.max([r['err'][n] for r in rows]):.2f} %"
                for n in names
            )
            + f"; front mean {np.mean([r['front'] for r in rows]):.1f} min "
            f"{min(r['front'] for r in rows)}; run {np.mean([r['time_s'] for r in rows]):.1f} s"
        )
        for s, r in enumerate(rows):
            r2 = "  ".join(
                f"{n} R2 train {fmt_r2(q['train'])} cv {fmt_r2(q['cv'])} "
                f"hold-out {fmt_r2(q['holdout'])} model {fmt_r2(q['model_holdout'])}"
                for n, q in ((n, r["r2"][n]) for n in names)
            )
            mins = ", ".join(f"{n} {v:.3f}" for n, v in r["min_pred"].items())
            errs = ", ".join(f"{n} {v:.2f} %" for n, v in r["err"].items())
            print(
                f"    seed {s}: HV {r['hv_ratio']:.4f}, error {errs}, front {r['front']}, "
                f"lowest predicted {mins}, {r['warnings']} WARN\n      {r2}"
            )


def judge() -> None:
    t5 = json.loads(TABLES.read_text())["table5_optimum"]
    x_paper = np.array(
        [t5[k] for k in ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")]
    )
    x0 = design_of(SeatParams())
    X, F, _ = pl.reference_front(pl.OptimizerConfig(reference_front=True))
    print(
        f"\n== 2. the true front (reference, {len(F)} points): TR {F[:, 0].min():.4f}-"
        f"{F[:, 0].max():.4f}, f {F[:, 1].min():.4f}-{F[:, 1].max():.4f} Hz; design min "
        f"{np.round(X.min(axis=0), 3).tolist()} max {np.round(X.max(axis=0), 3).tolist()}"
    )
    print("   the paper's Table 5 optimum against the default seat (TR [1], f [Hz])")
    print(f"  default seat {np.round(x0, 3).tolist()}, Table 5 optimum {x_paper.tolist()}")
    for friction in ("none", "equivalent", "coulomb"):
        o = SeatObjectives(friction=friction)
        a, b = o.evaluate_one(x0), o.evaluate_one(x_paper)
        dominated = bool(np.all(a <= b) and np.any(a < b))
        print(
            f"  {friction:10s}: default TR {a[0]:.3f} f {a[1]:.3f}; Table 5 TR {b[0]:.3f} "
            f"f {b[1]:.3f}; dominated by the default seat: {dominated}"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--problem", default="paper")
    ap.add_argument("--accuracy-seeds", type=int, default=10)
    ap.add_argument("--skip-judge", action="store_true")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    pipelines(args)
    if not args.skip_judge:
        judge()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
