"""The paper's problem (Section 5): minimise the peak transmissibility TR and the resonance
frequency f of the cushion response over x = [K1, C1, K2, C2], no constraints.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from seat_common.settings import SettingSpec, load_specs
from seat_sim.params import SeatParams

from ..space import DesignSpace, design_of, space_from_settings
from . import register_problem
from .base import Problem, Quantity
from .seat_model import (
    SeatObjectives,
    SweepSettings,
    base_seat_from_settings,
    coulomb_objectives,
    scenarios_from_settings,
)

MAX_COULOMB_SIM_SECONDS = 2e6  # simulated sweep seconds in coulomb mode (bench: CPU per sweep)


def _warm_up_worker() -> None:
    """One short sweep, so that the numba caches and the analysis code are loaded before a
    pool worker's first design.
    """
    from seat_analysis import analysis  # noqa: F401

    coulomb_objectives(SeatParams(), 0.5, 20.0, SweepSettings(100.0, 10.0, 2.0))


@register_problem
@dataclass(frozen=True)
class PaperProblem(Problem):
    """TR and f of the cushion response (`SeatObjectives`), the paper's two objectives."""

    name: ClassVar[str] = "paper"
    summary: ClassVar[str] = "the paper's peak TR and resonance frequency f, no constraints"
    pipeline: ClassVar[str] = "paper"  # Table 3's GA-BP unless asked otherwise
    settings: ClassVar[tuple[SettingSpec, ...]] = tuple(
        load_specs("seat_optimizer.problems", "paper.yaml").values()
    )
    objectives: ClassVar[tuple[Quantity, ...]] = (
        Quantity("tr", "1", "TR", "peak transmissibility of the cushion response"),
        Quantity("f_hz", "Hz", "f", "resonance frequency"),
    )

    invalid_hint: ClassVar[str] = "have a resonance in the band; widen the band or the bounds"

    model: SeatObjectives
    space: DesignSpace = field(default_factory=DesignSpace)

    @classmethod
    def from_settings(cls, s: Mapping) -> PaperProblem:
        model = SeatObjectives(
            base_seat_from_settings(s),
            s["friction"],
            s["f_low_hz"],
            s["f_high_hz"],
            scenarios_from_settings(s),
            SweepSettings(s["sweep_rate_hz"], s["sweep_duration_s"], s["sweep_rms_mps2"]),
        )
        return cls(model, space_from_settings(s))

    @classmethod
    def check_settings(cls, s: Mapping) -> None:
        if s["friction"] != "coulomb":
            return
        if s["f_high_hz"] >= s["sweep_rate_hz"] / 2:
            raise ValueError(
                f"f_high_hz ({s['f_high_hz']:g}) must be below half the sweep rate "
                f"({s['sweep_rate_hz'] / 2:g} Hz)"
            )
        if s["reference_front"]:
            raise ValueError(
                "reference_front needs a linear friction mode: on the coulomb "
                "model each design is a ~0.13 s sweep simulation, and the "
                "reference run needs ~10^5-10^6 of them"
            )
        n_scen = len(scenarios_from_settings(s))
        sims = (
            s["samples"]
            + s["holdout_samples"]
            + s["infill_rounds"] * s["infill_points"]
            + (s["verify_points"] or s["nsga_population"])
            + 1
        ) * n_scen
        secs = sims * s["sweep_duration_s"]
        if secs > MAX_COULOMB_SIM_SECONDS:
            raise ValueError(
                f"{sims} coulomb sweeps of {s['sweep_duration_s']:g} s "
                f"({secs:.3g} simulated s) exceed {MAX_COULOMB_SIM_SECONDS:.0e} s"
            )

    @property
    def parallel(self) -> bool:  # type: ignore[override]
        return not self.model.linear

    def evaluate(self, x) -> np.ndarray:
        return self.model.evaluate_one(x)

    def evaluate_batch(self, X) -> np.ndarray | None:
        return self.model.evaluate_batch_exact(X) if self.model.linear else None

    def baseline_design(self) -> np.ndarray:
        return design_of(self.model.base)

    @property
    def worker_initializer(self):
        return _warm_up_worker

    @property
    def scenarios_per_design(self) -> int:
        return len(self.model.scenarios)

    def describe(self) -> dict:
        m = self.model
        objectives = super().describe()["objectives"]
        objectives.update(
            {
                "band_hz": [m.f_low_hz, m.f_high_hz],
                "evaluation": (
                    "exact frequency response (seat_sim.model.resonance)"
                    if m.linear
                    else "rig sweep simulation read by seat_analysis.analyze_records"
                ),
                "worst_case_over_scenarios": len(m.scenarios) > 1,
            }
        )
        return {
            "scenarios": [s.as_dict(m.base) for s in m.scenarios],
            "friction": m.friction,
            "objectives": objectives,
        }
