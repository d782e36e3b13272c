"""The optimization pipeline, shared by the node and the CLI (no rclpy): the stages of
`stages/` composed into one deterministic run. What each stage does and what its numbers
mean: docs/optimizer.md.
"""

from __future__ import annotations

import concurrent.futures
import time
from typing import Any

import torch

from .blas import single_threaded_blas
from .cancel import Cancel, OptimizationCancelled, Progress
from .config import IMPROVED_OVERRIDES, PRESETS, OptimizerConfig, load_config_file
from .executors import TrueModelEvaluator
from .nsga import reference_front
from .problems import build_problem
from .settings import OPTIMIZER_SETTINGS, check_settings, default_settings
from .stages import (
    RunContext,
    assess,
    decide,
    final_search,
    hypervolume_report,
    infill,
    report,
    sample,
    start_designs,
    verify,
)

__all__ = [
    "IMPROVED_OVERRIDES",
    "OPTIMIZER_SETTINGS",
    "PRESETS",
    "OptimizationCancelled",
    "OptimizerConfig",
    "build_problem",
    "check_settings",
    "default_settings",
    "load_config_file",
    "reference_front",
    "run_optimization",
]


def run_optimization(
    config: OptimizerConfig | None = None,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
    executor: concurrent.futures.Executor | Any | None = None,
) -> dict:
    """Run the whole pipeline; returns the INTERFACES.md optimize JSON as a dict.

    progress(stage, generation, fraction): stage in baseline, sampling, holdout, the
    surrogate's training stages (ga, bp, gp, ...), nsga2, infill, verification, reference,
    done; generation = the stage's generation / epoch / design counter; fraction = overall
    fraction done in [0, 1]. cancel(): polled at every generation, epoch and design; True
    raises OptimizationCancelled (nothing partial is returned). executor: runs the
    true-model evaluations: a concurrent.futures.Executor or anything with its `submit`, such
    as a Dask Client (default: in-process, or a process pool of `workers` for costly
    designs). Deterministic for config.seed.
    """
    cfg = config or OptimizerConfig()
    prev_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.torch_threads)
    try:
        with single_threaded_blas():
            return _run(cfg, progress, cancel, executor)
    finally:
        torch.set_num_threads(prev_threads)


def _run(cfg: OptimizerConfig, progress, cancel, executor) -> dict:
    t_start = time.perf_counter()
    problem = build_problem(cfg)
    with TrueModelEvaluator(problem, cfg.workers, executor=executor) as evaluator:
        ctx = RunContext.create(cfg, problem, evaluator, progress, cancel)
        samples = sample(ctx)
        assessment = assess(ctx, samples)
        grown = infill(ctx, assessment.model, samples)
        start = start_designs(ctx, grown.X_train, grown.Y_train)
        proposals = final_search(ctx, grown.model, grown.nsga_seconds, start)
        verified = verify(ctx, proposals, grown.pool)
    decision = decide(ctx, samples, verified)
    hv = hypervolume_report(ctx, samples, grown, verified, decision)
    ctx.timing["total"] = time.perf_counter() - t_start
    result = report(ctx, samples, assessment, grown, proposals, verified, decision, hv)
    if progress is not None:
        progress("done", 0, 1.0)
    return result
