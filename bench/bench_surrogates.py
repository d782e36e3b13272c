"""Surrogate benchmark: what each pipeline's surrogate predicts and what NSGA-II makes of it,
measured in one run, over --seeds seeds (0 .. N-1).

1. Per pipeline: `paper_published` (GA-BP as the paper trains it: linear inputs, outputs and
   output layer, one network, no decay), `paper` (GA-BP with the safeguards, Table 3's
   pipeline) and `improved` (GP + infill, the default pipeline): the hypervolume ratio to
   the reference front (NSGA-II on the exact model, 500 x 1000), the selected design's
   prediction error per output, the verified front's size, the lowest value predicted
   anywhere on the predicted front, R^2 on the training samples next to CV, hold-out (mean
   over the accuracy runs) and the optimised model's own hold-out, the WARNs and the run
   time. With `--problem comfort` (under --input) the true model is the comfort problem's
   linearised path (`comfort_evaluation = linearised`: the reference front needs a cheap
   true model) and the reference front is built once per bench run (reference.py): NSGA-II
   on the true model (--reference-budget population x generations) with an archive of
   every design it evaluated, its hypervolume at doubling generations, then
   epsilon-constraint passes (SLSQP on the true model, --reference-levels levels per
   objective) until a pass gains less than 0.01 %; how much each pipeline's verified front
   adds to it is printed, and the ratio is taken against the non-dominated union of the
   reference and every pipeline's verified front (written with its budget and convergence
   to --reference-out). --jobs 2 builds the reference in a second process beside the
   pipeline runs.
2. The true front (the reference), and the paper's Table 5 optimum against the default
   seat in every friction mode (TR, f, whether the default seat dominates it).
3. `--time-domain-seeds N`: the comfort problem's default command (`optimize --problem
   comfort --input EM3 --seed s`: the time-domain friction model, GP + infill) for seeds
   0 .. N-1, and the paper's pipeline on it (`-p pipeline=paper`): issue 10's "Done when"
   per seed (SEAT change, variables at a bound, constraints, distinct front designs, the
   selection's prediction errors); the accuracy assessment off (its random streams are its
   own: the same front and selection).

    .venv/bin/python bench/bench_surrogates.py [--seeds 5] [--problem paper|comfort]
        [--input EM3] [--reference-budget 100x100] [--holdout-samples 100]
        [--pipelines paper_published,paper,improved] [--skip-judge] [--time-domain-seeds 5]
        [--reference-levels 25] [--reference-out comfort_reference.json] [--jobs 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np

from seat_optimizer import pipeline as pl
from seat_optimizer import reference as refmod
from seat_optimizer.blas import single_threaded_blas
from seat_optimizer.nsga import REFERENCE_SEED, nsga_settings
from seat_optimizer.presets import PRESETS
from seat_optimizer.problems.seat_model import SeatObjectives
from seat_optimizer.space import DESIGN_KEYS, PAPER_BOUNDS, design_of
from seat_sim.params import SeatParams

TABLES = Path(__file__).resolve().parents[1] / "ros_ws/src/seat_sim/config/paper_tables.json"
PIPELINES = ("paper_published", "paper", "improved")
PAPER = {"pipeline": "paper"}
NO_ACCURACY = {"accuracy_seeds": 0, "holdout_samples": 0}


def run_one(preset: str, seed: int, problem: str, accuracy_seeds: int, extra=None) -> dict:
    over = {**PRESETS[preset], "seed": seed, "problem": problem, **(extra or {})}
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
    if args.problem == "comfort":
        return comfort_pipelines(args)
    extra: dict = {}
    print(f"\n== 1. pipelines on problem {args.problem!r} {extra}, seeds 0..{args.seeds - 1}")
    for name in args.pipelines.split(","):
        rows = [
            row_of(run_one(name, s, args.problem, args.accuracy_seeds, extra))
            for s in range(args.seeds)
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


def checkpoints(generations: int) -> list[int]:
    """Doubling generations up to `generations` (the last included)."""
    out, g = [], generations
    while g >= 10 and len(out) < 6:
        out.append(g)
        g //= 2
    return sorted(out) or [generations]


def build_reference(settings: dict, pop: int, gens: int, levels: int) -> dict:
    """The comfort problem's reference front (reference.py) on the linearised true model,
    with its convergence record; run in the bench's second process with --jobs 2.
    """
    with single_threaded_blas():
        cfg = pl.OptimizerConfig.from_mapping(settings)
        problem = pl.build_problem(cfg)
        F_base = problem.evaluate(problem.baseline_design())[: problem.n_obj]
        X = problem.space.latin_hypercube(50, np.random.default_rng(0))
        t0 = time.process_time()
        for x in X:
            problem.evaluate(x)
        cost = (time.process_time() - t0) / len(X)
        lines = [
            f"    cost of one true evaluation: {1e3 * cost:.1f} ms CPU (50 designs); the "
            f"NSGA-II budget {pop * gens} evaluations ~ {pop * gens * cost:.0f} s"
        ]
        t0 = time.process_time()
        ref = refmod.reference_front(
            problem,
            nsga_settings(cfg, pop, gens),
            REFERENCE_SEED,
            checkpoints(gens),
            F_base,
            levels=levels,
            log=lines.append,
        )
        return {
            "X": ref.X.tolist(),
            "Y": ref.Y.tolist(),
            "F_base": F_base.tolist(),
            "evaluations": len(ref.archive),
            "nsga": ref.nsga,
            "passes": ref.passes,
            "seconds": ref.seconds,
            "cpu_s": time.process_time() - t0,
            "log": lines,
        }


def comfort_pipelines(args) -> None:
    pop, gens = (int(v) for v in args.reference_budget.split("x"))
    base = {"problem": "comfort", "input": args.input, "comfort_evaluation": "linearised"}
    extra = {**base, "holdout_samples": args.holdout_samples}
    print(
        f"\n== 1. pipelines on the comfort problem {extra}, seeds 0..{args.seeds - 1}; "
        f"reference: NSGA-II {pop} x {gens} on the true model + epsilon-constraint polish "
        f"({args.reference_levels} levels per objective)"
    )
    job = None
    pool = None
    if args.jobs > 1:
        pool = concurrent.futures.ProcessPoolExecutor(
            1, mp_context=multiprocessing.get_context("spawn")
        )
        job = pool.submit(build_reference, base, pop, gens, args.reference_levels)
    runs = {}
    for name in args.pipelines.split(","):
        runs[name] = []
        preset, *sets = name.split("+")  # improved+closed_forms=surrogate: a variant
        variant = {
            k: json.loads(v) if v[:1].isdigit() else v for k, v in (a.split("=", 1) for a in sets)
        }
        for s in range(args.seeds):
            over = {**PRESETS[preset], "seed": s, "accuracy_seeds": args.accuracy_seeds, **extra}
            over.update(variant)
            t0 = time.perf_counter()
            res = pl.run_optimization(pl.OptimizerConfig.from_mapping(over))
            res["_wall_s"] = time.perf_counter() - t0
            runs[name].append(res)
            print(f"    ran {name} seed {s}: {res['_wall_s']:.0f} s", flush=True)
    ref = job.result() if job else build_reference(base, pop, gens, args.reference_levels)
    if pool:
        pool.shutdown()
    problem = pl.build_problem(pl.OptimizerConfig.from_mapping(base))
    hv = refmod.baseline_hypervolume(ref["F_base"])
    k = problem.n_obj
    Y_ref = np.array(ref["Y"])
    names = problem.output_names
    print(
        f"  reference: {ref['evaluations']} true evaluations, {ref['seconds']:.0f} s "
        f"({ref['cpu_s']:.0f} s CPU), {len(Y_ref)} front designs; convergence (HV, the "
        "pipeline's normalisation: by the default seat, reference point the default seat):"
    )
    for line in ref["log"]:
        print(line)

    def front_of(res) -> np.ndarray:
        return np.array([[r[n] for n in names] for r in res["pareto_front"]], float).reshape(
            -1, len(names)
        )

    fronts = [front_of(r) for rs in runs.values() for r in rs]
    union = np.vstack([Y_ref, *fronts])
    union = union[problem.front(union)]
    hv_ref, hv_union = hv(Y_ref[:, :k]), hv(union[:, :k])
    print(
        f"  every pipeline front joined to it: HV {hv_ref:.6f} -> {hv_union:.6f} "
        f"({100 * (hv_union / hv_ref - 1):+.4f} %); the ratios below are to the union"
    )
    for name, rs in runs.items():
        rows = []
        for res in rs:
            F = front_of(res)
            sel = res["selected"] or {}
            err = {n: (sel.get("relative_error_pct") or {}).get(n, float("nan")) for n in names[:k]}
            rows.append(
                {
                    "ratio": hv(F[:, :k]) / hv_union if len(F) else 0.0,
                    "adds": refmod.dominated_share(Y_ref[:, :k], F[:, :k], hv) if len(F) else 0.0,
                    "err": err,
                    "front": len(F),
                    "time": res["timing_s"]["total"],
                    "n_true": res["true_simulations"]["optimization_total"],
                }
            )
        ratios = np.array([r["ratio"] for r in rows])
        print(
            f"  {name}: HV ratio mean {ratios.mean():.4f} min {ratios.min():.4f}; "
            + "; ".join(
                f"selected error {n} mean {np.mean([abs(r['err'][n]) for r in rows]):.3f} % "
                f"max {np.max([abs(r['err'][n]) for r in rows]):.3f} %"
                for n in names[:k]
            )
            + f"; front mean {np.mean([r['front'] for r in rows]):.1f}; run "
            f"{np.mean([r['time'] for r in rows]):.1f} s"
        )
        for s, r in enumerate(rows):
            errs = ", ".join(f"{n} {v:.3f} %" for n, v in r["err"].items())
            print(
                f"    seed {s}: HV ratio {r['ratio']:.4f} (adds {100 * r['adds']:+.4f} % to "
                f"the reference), error {errs}, front {r['front']}, {r['n_true']} true "
                "evaluations"
            )
    if args.reference_out:
        Path(args.reference_out).write_text(
            json.dumps(
                {
                    "settings": base,
                    "method": "NSGA-II on the true model with an archive, then "
                    "epsilon-constraint SLSQP passes (seat_optimizer.reference)",
                    "budget": {
                        "population": pop,
                        "generations": gens,
                        "levels": args.reference_levels,
                    },
                    **{
                        k_: ref[k_] for k_ in ("evaluations", "nsga", "passes", "seconds", "F_base")
                    },
                    "hv_reference": hv_ref,
                    "hv_with_pipeline_fronts": hv_union,
                    "names": list(names),
                    "front_X": ref["X"],
                    "front_Y": ref["Y"],
                },
                indent=1,
            )
        )
        print(f"  reference front written to {args.reference_out}")


def judge() -> None:
    t5 = json.loads(TABLES.read_text())["table5_optimum"]
    x_paper = np.array(
        [t5[k] for k in ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")]
    )
    x0 = design_of(SeatParams())
    X, F, _ = pl.reference_front(pl.OptimizerConfig.preset("paper", reference_front=True))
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


def at_bounds(params: dict) -> int:
    """How many design variables of `params` (paper units) lie within 1 % of a bound."""
    x = np.array([params[k] for k in DESIGN_KEYS])
    return sum(min(v - lo, hi - v) <= 0.01 * (hi - lo) for v, (lo, hi) in zip(x, PAPER_BOUNDS))


def time_domain(args) -> None:
    print(
        f"\n== 3. comfort problem under {args.input}, time domain, default budget, seeds "
        f"0..{args.time_domain_seeds - 1} (accuracy assessment off)"
    )
    for label, over in (("default (GP + infill)", {}), ("paper pipeline (GA-BP)", PAPER)):
        rows = []
        for s in range(args.time_domain_seeds):
            cfg = pl.OptimizerConfig.from_mapping(
                {"input": args.input, "seed": s, **NO_ACCURACY, **over}
            )
            t0 = time.perf_counter()
            r = pl.run_optimization(cfg)
            wall = time.perf_counter() - t0
            sel, base = r["selected"], r["baseline"]
            front = {tuple(np.round([p[k] for k in DESIGN_KEYS], 3)) for p in r["pareto_front"]}
            rows.append(
                (
                    100 * (sel["simulated"]["seat"] / base["seat"] - 1),
                    abs(sel["relative_error_pct"]["seat"]),
                    abs(sel["relative_error_pct"]["travel_mm"]),
                    len(front),
                    at_bounds(sel["params"]),
                    all(c["met"] for c in r["constraints"]),
                    wall,
                )
            )
            print(
                f"    seed {s}: SEAT {base['seat']:.3f} -> {sel['simulated']['seat']:.3f} "
                f"({rows[-1][0]:+.1f} %), error SEAT {rows[-1][1]:.2f} % travel "
                f"{rows[-1][2]:.2f} %, {rows[-1][3]} distinct front designs, "
                f"{rows[-1][4]} at a bound, constraints met {rows[-1][5]}, {wall:.0f} s"
            )
        a = np.array(rows, float)
        print(
            f"  {label}: SEAT change mean {a[:, 0].mean():+.1f} % (worst {a[:, 0].max():+.1f}"
            f" %), error SEAT mean {a[:, 1].mean():.2f} % max {a[:, 1].max():.2f} %, travel "
            f"mean {a[:, 2].mean():.2f} % max {a[:, 2].max():.2f} %; front min "
            f"{int(a[:, 3].min())}; at a bound max {int(a[:, 4].max())}; constraints met "
            f"{int(a[:, 5].sum())}/{len(a)}; run mean {a[:, 6].mean():.0f} s"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--problem", default="paper")
    ap.add_argument("--accuracy-seeds", type=int, default=10)
    ap.add_argument("--skip-judge", action="store_true")
    ap.add_argument("--input", default="EM3", help="comfort: the floor input")
    ap.add_argument(
        "--reference-budget",
        default="100x320",
        help="comfort: the reference NSGA-II's population x generations",
    )
    ap.add_argument("--skip-pipelines", action="store_true")
    ap.add_argument(
        "--pipelines",
        default=",".join(PIPELINES),
        help="part 1's presets; comfort: a preset may carry settings, improved+key=value",
    )
    ap.add_argument(
        "--holdout-samples", type=int, default=100, help="comfort: hold-out designs per run"
    )
    ap.add_argument("--time-domain-seeds", type=int, default=0)
    ap.add_argument(
        "--reference-levels", type=int, default=25, help="comfort: epsilon levels per objective"
    )
    ap.add_argument("--reference-out", default="", help="comfort: write the reference front here")
    ap.add_argument("--jobs", type=int, default=1, help="comfort: 2 = reference beside the runs")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    if not args.skip_pipelines:
        pipelines(args)
    if not args.skip_judge:
        judge()
    if args.time_domain_seeds:
        time_domain(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
