"""Optimizer benchmark: the paper's pipeline and the improved one, measured in one run.

1. Wall time of the paper's configuration end to end (preset paper: 30 LHS samples, GA-BP with
   the 10-run accuracy assessment, NSGA-II 50 x 100, verification of the front) on the linear
   model, cold (first run in the process) and warm, with the time share of each stage
   (target <= 15 s on 2 cores). The torch import is timed separately.
2. Surrogate accuracy: R^2 / MAE / RMSE, mean +- sd over 10 training runs, by repeated
   5-fold cross-validation on the samples and on 100 fresh true simulations (hold-out), for
   GA-BP and the GP, at 30 samples (the paper's size) and at 20 (the improved pipeline's).
3. Hypervolume ratio of the verified front to a reference front (NSGA-II directly on the
   exact model with 100x the surrogate run's budget: 500 x 1000 evaluations), for the
   paper's pipeline and the improved one (GP + 6 infill rounds) at equal numbers of true
   simulations (80 each), over --seeds seeds; selected-design prediction errors; infill log.
4. Process pool: linear (does not pay) and coulomb (2 workers) sampling of 30 designs; one
   paper-configuration run on the coulomb model (skip with --skip-coulomb).
5. The comfort problem (the default) under EM3 at its default budget, end to end through
   the `optimize` executable: the default command (`optimize --problem comfort --input EM3
   --seed 1`: GP + infill, 80 true evaluations plus the hold-out) and the paper's pipeline
   on it (`-p pipeline=paper`: GA-BP, Table 3); wall and CPU time, stage shares (target
   <= 120 s on 2 cores), the Done-when figures of issue 10; skip with --skip-comfort.

    .venv/bin/python bench/bench_optimizer.py [--seeds 5] [--skip-coulomb] [--skip-comfort]
        [--only-comfort]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

T_IMPORT = time.perf_counter()
import torch  # noqa: E402

T_TORCH = time.perf_counter() - T_IMPORT

import numpy as np  # noqa: E402

from seat_optimizer import pipeline as pl  # noqa: E402
from seat_optimizer.executors import TrueModelEvaluator  # noqa: E402
from seat_optimizer.problems.paper import PaperProblem  # noqa: E402
from seat_optimizer.problems.seat_model import SeatObjectives  # noqa: E402
from seat_optimizer.space import space_from_settings  # noqa: E402

STAGES = (
    "baseline",
    "sampling",
    "holdout",
    "surrogate",
    "infill",
    "nsga2",
    "verification",
    "decision",
    "reference",
)


def fmt_metrics(summary: dict) -> str:
    out = []
    for name in ("tr", "f_hz"):
        m = summary[name]
        out.append(
            f"{name:4s} R2 {m['r2']:.3f}+-{m['r2_sd']:.3f}  MAE {m['mae']:.4f}+-"
            f"{m['mae_sd']:.4f}  RMSE {m['rmse']:.4f}+-{m['rmse_sd']:.4f}"
        )
    return "\n      ".join(out)


def stage_shares(timing: dict) -> str:
    total = timing["total"]
    return ", ".join(
        f"{k} {timing[k]:.2f} s ({100 * timing[k] / total:.0f} %)"
        for k in STAGES
        if timing.get(k, 0) > 0.0005
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--skip-coulomb", action="store_true")
    ap.add_argument("--skip-comfort", action="store_true")
    ap.add_argument("--only-comfort", action="store_true", help="part 5 only")
    args = ap.parse_args()
    print(
        f"cores: {os.cpu_count()}, torch {torch.__version__} (import {T_TORCH:.2f} s), "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    if args.only_comfort:
        comfort_wall_time()
        return 0

    # ---- 1. paper configuration, end to end
    print("\n== 1. paper configuration end to end (linear 'equivalent' model)")
    cfg_paper = pl.OptimizerConfig.preset("paper")
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-c",
            "from seat_optimizer import pipeline as p; "
            "p.run_optimization(p.OptimizerConfig.preset('paper'))",
        ],
        check=True,
    )
    print(
        f"  fresh process (python start, imports incl. torch, run): "
        f"{time.perf_counter() - t0:.2f} s wall"
    )
    runs = []
    for label in ("cold", "warm"):
        t0 = time.perf_counter()
        res = pl.run_optimization(cfg_paper)
        wall = time.perf_counter() - t0
        runs.append(res)
        print(f"  {label}: {wall:.2f} s wall  [{stage_shares(res['timing_s'])}]")
    paper0 = runs[-1]
    n_nets = cfg_paper.accuracy_seeds * (cfg_paper.cv_folds * cfg_paper.cv_repeats + 1)
    print(
        f"  (surrogate stage = the optimised network + {n_nets} networks of the accuracy "
        f"assessment trained in one batch: 10 runs x (5 folds x 2 repeats + 1 on all "
        f"samples))"
    )
    c1 = cfg_paper.replace(accuracy_seeds=0, holdout_samples=0)
    r1 = pl.run_optimization(c1)
    print(
        f"  without the accuracy assessment: {r1['timing_s']['total']:.2f} s "
        f"[{stage_shares(r1['timing_s'])}]"
    )

    # ---- 2. surrogate accuracy
    print(
        "\n== 2. surrogate accuracy, mean +- sd over 10 training runs "
        "(physical units: TR [1], f [Hz])"
    )
    space = space_from_settings(cfg_paper)
    acc_rows = [("GA-BP, 30 samples (paper)", paper0["surrogate"])]
    for label, over in (
        ("GP Matern-3/2, 30 samples", {"surrogate": "gp", "samples": 30}),
        ("GP Matern-3/2, 20 samples", {"surrogate": "gp", "samples": 20}),
        ("GA-BP, 20 samples", {"samples": 20}),
    ):
        c = cfg_paper.replace(**over, nsga_generations=1, verify_points=1)
        acc_rows.append((label, pl.run_optimization(c)["surrogate"]))
    for label, s in acc_rows:
        print(f"  {label}")
        print(f"    CV ({s['cv']['folds']}-fold x {s['cv']['repeats']}): {fmt_metrics(s['cv'])}")
        print(f"    hold-out ({s['holdout']['n']} fresh simulations): {fmt_metrics(s['holdout'])}")
    print(
        "  paper Table 4 (average of 10): TR R2 0.916 MAE 0.252 RMSE 0.193; "
        "f R2 0.923 MAE 0.224 RMSE 0.288"
    )

    # ---- 3. hypervolume: paper vs improved at equal true simulations
    print("\n== 3. reference front and hypervolume ratios at equal numbers of true simulations")
    t0 = time.perf_counter()
    cfg_ref = cfg_paper.replace(reference_front=True)
    _, F_ref, secs = pl.reference_front(cfg_ref)
    print(
        f"  reference: NSGA-II on the exact model, {cfg_ref.reference_population} x "
        f"{cfg_ref.reference_generations} = "
        f"{cfg_ref.reference_population * cfg_ref.reference_generations} evaluations, "
        f"{len(F_ref)} points, TR {F_ref[:, 0].min():.4f}-{F_ref[:, 0].max():.4f}, "
        f"f {F_ref[:, 1].min():.4f}-{F_ref[:, 1].max():.4f} Hz, {secs:.1f} s "
        f"(wall {time.perf_counter() - t0:.1f} s)"
    )
    table = {}
    for name, make in (
        ("paper", lambda s: cfg_paper.replace(seed=s, reference_front=True)),
        (
            "improved",
            lambda s: pl.OptimizerConfig.improved(problem="paper", seed=s, reference_front=True),
        ),
    ):
        rows = []
        for s in range(args.seeds):
            t1 = time.perf_counter()
            r = pl.run_optimization(make(s))
            wall = time.perf_counter() - t1
            hv, sel = r["hypervolume"], r["selected"]
            rows.append(
                (
                    hv["ratio"],
                    hv["front_normalized"]["ratio"],
                    sel["relative_error_pct"]["tr"],
                    sel["relative_error_pct"]["f_hz"],
                    len(r["pareto_front"]),
                    r["true_simulations"]["optimization_total"],
                    wall,
                    r["timing_s"]["total"] - r["timing_s"]["reference"],
                    r,
                )
            )
        table[name] = rows
        a = np.array([row[:8] for row in rows], float)
        print(
            f"  {name:8s} ({args.seeds} seeds, {a[0, 5]:.0f} true simulations each): "
            f"HV ratio {a[:, 0].mean():.4f} (min {a[:, 0].min():.4f}); front-normalised "
            f"{a[:, 1].mean():.3f} (min {a[:, 1].min():.3f}); selected error TR "
            f"{a[:, 2].mean():.3f} % (max {a[:, 2].max():.3f}), f {a[:, 3].mean():.3f} % "
            f"(max {a[:, 3].max():.3f}); front points {a[:, 4].mean():.1f}; run time "
            f"without reference {a[:, 7].mean():.1f} s"
        )
        for s, row in enumerate(rows):
            r = row[8]
            sel = r["selected"]
            print(
                f"    seed {s}: HV {row[0]:.4f} / {row[1]:.3f}  selected "
                f"K1 {sel['params']['K1_N_per_mm']:.2f} C1 {sel['params']['C1_Ns_per_mm']:.2f}"
                f" K2 {sel['params']['K2_N_per_mm']:.2f} C2 {sel['params']['C2_Ns_per_mm']:.3f}"
                f"  TR pred {sel['predicted']['tr']:.4f} sim {sel['simulated']['tr']:.4f}"
                f"  f pred {sel['predicted']['f_hz']:.4f} sim {sel['simulated']['f_hz']:.4f}"
                f"  ({len(r['pareto_front'])} front points)"
            )
    imp0 = table["improved"][0][8]
    print(
        "  improved, seed 0, infill rounds (errors of the surrogate on the designs it "
        "proposed, before adding them):"
    )
    for rnd in imp0["infill"]:
        m, mx = rnd["mean_relative_error_pct"], rnd["max_relative_error_pct"]
        print(
            f"    round {rnd['round']}: train {rnd['train_samples_before']} -> +{rnd['added']}"
            f"  mean |err| TR {m['tr']:.3f} % f {m['f_hz']:.3f} %  max TR {mx['tr']:.3f} % "
            f"f {mx['f_hz']:.3f} %"
        )
    fm = imp0["surrogate"]["final_model"]
    print(
        f"    final GP ({fm['train_samples']} samples) on the hold-out set: TR R2 "
        f"{fm['holdout']['tr']['r2']:.3f}, f R2 {fm['holdout']['f_hz']['r2']:.3f} "
        "(accurate near the front, not globally)"
    )
    for name in ("paper", "improved"):
        r = table[name][0][8]
        b = r["baseline"]
        red = b["reduction_pct"]
        print(
            f"  {name} seed 0, Table 6 style: default seat TR {b['tr']:.3f} f {b['f_hz']:.3f}"
            f" Hz; best sample TR {b['best_sample']['tr']:.3f} f "
            f"{b['best_sample']['f_hz']:.3f}; selected TR {r['selected']['simulated']['tr']:.3f}"
            f" f {r['selected']['simulated']['f_hz']:.3f}; reduction vs default "
            f"{red['vs_baseline']['tr']:.1f} % / {red['vs_baseline']['f_hz']:.1f} %, vs best "
            f"sample {red['vs_best_sample']['tr']:.1f} % / {red['vs_best_sample']['f_hz']:.1f} %"
        )

    # ---- 4. process pools
    print("\n== 4. true-model evaluation: serial vs a process pool of 2 (30 LHS designs)")
    X = space.latin_hypercube(30, np.random.default_rng(0))
    for friction in ("equivalent", "coulomb"):
        if friction == "coulomb" and args.skip_coulomb:
            continue
        o = SeatObjectives(friction=friction)
        t0 = time.perf_counter()
        Fs = np.array([o.evaluate_one(x) for x in X])
        t_serial = time.perf_counter() - t0
        t0 = time.perf_counter()
        with TrueModelEvaluator(PaperProblem(o), workers=2, parallel=True) as ev:
            Fp = ev(X)
        t_pool = time.perf_counter() - t0
        same = np.array_equal(Fs, Fp)
        print(
            f"  {friction:10s}: serial {t_serial:.3f} s, pool(2) incl. start-up "
            f"{t_pool:.3f} s (identical: {same})"
        )
    if not args.skip_coulomb:
        cfg_c = cfg_paper.replace(friction="coulomb")
        t0 = time.perf_counter()
        rc = pl.run_optimization(cfg_c)
        wall = time.perf_counter() - t0
        sel = rc["selected"]
        print(
            f"  paper configuration on the coulomb model: {wall:.1f} s wall, "
            f"{rc['true_simulations']['all']} sweep simulations  "
            f"[{stage_shares(rc['timing_s'])}]"
        )
        print(
            f"    selected TR pred {sel['predicted']['tr']:.4f} sim {sel['simulated']['tr']:.4f}"
            f", f pred {sel['predicted']['f_hz']:.4f} sim {sel['simulated']['f_hz']:.4f}; "
            f"hold-out {fmt_metrics(rc['surrogate']['holdout'])}"
        )
    if not args.skip_comfort:
        comfort_wall_time()
    return 0


def comfort_wall_time() -> None:
    """Part 5: `optimize --problem comfort --input EM3` in a fresh process, timed."""
    import json
    import resource
    import tempfile

    print("\n== 5. comfort problem under EM3, default budget, `optimize` end to end")
    exe = os.path.join(os.path.dirname(sys.executable), "optimize")
    runs = (("default (GP + infill)", []), ("paper pipeline (GA-BP)", ["-p", "pipeline=paper"]))
    for label, extra in runs:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "o.json")
            cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run(
                [exe, "--problem", "comfort", "--input", "EM3", "--seed", "1", "--quiet"]
                + ["--json", out, *extra],
                check=True,
            )
            wall = time.perf_counter() - t0
            cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            with open(out) as fh:
                res = json.load(fh)
        cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
        sel, base = res["selected"], res["baseline"]
        n = res["true_simulations"]
        print(
            f"  {label}: {wall:.1f} s wall, {cpu:.1f} s CPU (all processes), "
            f"{n['all']} true evaluations ({n['parallel']}), load average "
            f"{os.getloadavg()[0]:.1f}  [{stage_shares(res['timing_s'])}]"
        )
        print(
            f"    SEAT {base['seat']:.3f} -> {sel['simulated']['seat']:.3f} "
            f"({-res['baseline']['reduction_pct']['vs_baseline']['seat']:+.1f} %), travel "
            f"{base['travel_mm']:.2f} -> {sel['simulated']['travel_mm']:.2f} mm; predicted "
            f"within {sel['relative_error_pct']['seat']:.3f} % (SEAT), "
            f"{sel['relative_error_pct']['travel_mm']:.3f} % (travel); "
            f"{len(res['pareto_front'])} front designs; {at_bounds(sel['params'])} variables "
            f"at a bound; constraints met: {all(c['met'] for c in res['constraints'])}; "
            f"active: {', '.join(c['name'] for c in res['constraints'] if c['active']) or 'none'}"
        )


def at_bounds(params: dict) -> int:
    """How many design variables of `params` (paper units) lie within 1 % of a bound."""
    from seat_optimizer.space import DESIGN_KEYS, PAPER_BOUNDS

    x = np.array([params[k] for k in DESIGN_KEYS])
    return sum(min(v - lo, hi - v) <= 0.01 * (hi - lo) for v, (lo, hi) in zip(x, PAPER_BOUNDS))


if __name__ == "__main__":
    raise SystemExit(main())
