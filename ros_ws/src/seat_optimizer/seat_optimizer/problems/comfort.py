"""The comfort problem (issue 10; docs/optimizer.md, "The comfort problem"): minimise SEAT
(ISO 10326-1, Wk) under the vehicle's floor input and the r.m.s. suspension travel, over
x = [K1, C1, K2, C2], robust over the ISO 7096 light and heavy occupants, within the limits
a seat must meet (damping test TR, stroke, cushion sag, damping ratios). The true model is
the friction model in the time domain (`comfort_model`).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from seat_common.settings import SettingSpec, load_specs
from seat_sim.params import SeatParams

from ..parsing import parse_list
from ..space import DesignSpace, design_of, space_from_settings
from . import register_problem
from .base import Constraint, Problem, Quantity
from .comfort_model import OUTPUT_KEYS, STATIC_KEYS, TREND_KEYS, ComfortModel, DampingTest
from .floor_input import FloorInput, floor_input, is_em_class
from .seat_model import base_seat_from_settings

SEAT = Quantity("seat", "1", "SEAT", "SEAT (ISO 10326-1, Wk) under the input, worst occupant")
TRAVEL = Quantity(
    "travel_mm", "mm", "s_rms", "r.m.s. suspension travel under the input, worst occupant"
)
TR = Quantity("tr", "1", "TR", "ISO 7096 damping test: transmissibility at resonance")
TRAVEL_PEAK = Quantity(
    "travel_peak_mm", "mm", "s_max", "largest suspension travel under the input, worst occupant"
)
SAG = Quantity("sag_mm", "mm", "sag", "static cushion sag under the heaviest occupant")
ZETA = {
    key: Quantity(key, "1", f"zeta_{part[0]}", f"{what} damping ratio of the {part}, {how}")
    for key, part, what, how in (
        ("zeta_suspension_min", "suspension", "damper's", "lowest over the occupants"),
        ("zeta_suspension_max", "suspension", "damper's", "highest over the occupants"),
        ("zeta_cushion_min", "cushion", "cushion's", "lowest over the occupants"),
        ("zeta_cushion_max", "cushion", "cushion's", "highest over the occupants"),
    )
}
F_RES = Quantity("f_hz", "Hz", "f", "ISO 7096 damping test: resonance frequency")

SETTINGS = tuple(load_specs("seat_optimizer.problems", "comfort.yaml").values())


def _cached_input(spec, topic, fs, duration_s, seed) -> FloorInput:
    """The input, read or realised once per process (a bag again when it has changed)."""
    try:
        stamp = None if is_em_class(spec) else os.stat(spec).st_mtime_ns
    except OSError:
        stamp = None  # floor_input says what is wrong with it
    return _input_once(spec, topic, fs, duration_s, seed, stamp)


@functools.lru_cache(maxsize=8)
def _input_once(spec, topic, fs, duration_s, seed, stamp) -> FloorInput:
    return floor_input(spec, topic, fs, duration_s, seed)


def _warm_up_worker() -> None:
    """Compile the time-domain model once per pool worker before its first design."""
    from seat_sim import model

    model.simulate(SeatParams(), np.zeros(400), 200.0, "coulomb")


@register_problem
@dataclass(frozen=True, eq=False)
class ComfortProblem(Problem):
    """SEAT and r.m.s. travel under the input, with a seat's limits (module docstring)."""

    name: ClassVar[str] = "comfort"
    summary: ClassVar[str] = (
        "SEAT under the input (--input EM1..EM9 or a bag) and r.m.s. suspension travel, "
        "with the damping test, stroke, sag and damping-ratio limits"
    )
    settings: ClassVar[tuple[SettingSpec, ...]] = SETTINGS
    objectives: ClassVar[tuple[Quantity, ...]] = (SEAT, TRAVEL)
    invalid_hint: ClassVar[str] = "have finite outputs under the input; check the input"
    # the best comfort that gives up no travel against the base seat
    decision: ClassVar[str] = "improve"
    closed_form: ClassVar[tuple[str, ...]] = STATIC_KEYS  # sag m g / K2, damping ratios

    model: ComfortModel
    space: DesignSpace
    limits: tuple[Constraint, ...]
    path: str = "time_domain"
    input_spec: tuple = ()  # (input, topic, rate, duration, seed): rebuilds the input
    given: dict = field(default_factory=dict, repr=False)  # the settings it was built from

    @property
    def constraints(self) -> tuple[Constraint, ...]:  # type: ignore[override]
        return self.limits

    @property
    def outputs(self) -> tuple[Quantity, ...]:
        return (*super().outputs, F_RES)

    @classmethod
    def from_settings(cls, s: Mapping) -> ComfortProblem:
        spec = (
            s["input"],
            s["input_topic"],
            float(s["input_rate_hz"]),
            float(s["input_duration_s"]),
            int(s["input_seed"]),
        )
        return cls.build(s, spec)

    @classmethod
    def build(cls, s: Mapping, spec: tuple) -> ComfortProblem:
        base = base_seat_from_settings(s).replace(friction="coulomb")
        masses = tuple(parse_list("occupant_masses_kg", s["occupant_masses_kg"], "kg", 1.0, 300.0))
        test = DampingTest(
            s["damping_test_mass_kg"], 1e-3 * s["damping_test_amplitude_mm"], 0.5, 4.0
        )
        model = ComfortModel(base, _cached_input(*spec), masses, test)
        lo, hi = s["damping_ratio_min"], s["damping_ratio_max"]
        ratio_src = "damping ratio range (issue 10: no overdamped mode, no undamped one)"
        limits = (
            Constraint(TR, s["tr_limit"], "<=", "ISO 7096 damping test (75 kg, sine at resonance)"),
            Constraint(
                TRAVEL_PEAK,
                1e3 * base.stroke,
                "<=",
                "seat geometry: stroke to the end stop (no end-stop contact)",
            ),
            Constraint(SAG, s["sag_limit_mm"], "<=", "static cushion sag (seat design limit)"),
            Constraint(ZETA["zeta_suspension_min"], lo, ">=", ratio_src),
            Constraint(ZETA["zeta_suspension_max"], hi, "<=", ratio_src),
            Constraint(ZETA["zeta_cushion_min"], lo, ">=", ratio_src),
            Constraint(ZETA["zeta_cushion_max"], hi, "<=", ratio_src),
        )
        space = space_from_settings(s)
        return cls(model, space, limits, s["comfort_evaluation"], spec, dict(s))

    @classmethod
    def check_settings(cls, s: Mapping) -> None:
        if s["damping_ratio_min"] >= s["damping_ratio_max"]:
            raise ValueError(
                f"damping_ratio_min ({s['damping_ratio_min']:g}) must be below "
                f"damping_ratio_max ({s['damping_ratio_max']:g})"
            )
        masses = parse_list("occupant_masses_kg", s["occupant_masses_kg"], "kg", 1.0, 300.0)
        if not masses:
            raise ValueError("occupant_masses_kg needs at least one mass")
        if s["friction"] not in ("equivalent", "coulomb"):
            raise ValueError(
                f"friction {s['friction']!r} is the paper problem's setting: the comfort "
                "problem's true model is always the friction model (coulomb)"
            )
        if s["reference_front"] and s["comfort_evaluation"] != "linearised":
            raise ValueError(
                "reference_front needs comfort_evaluation linearised (the time-domain "
                "model costs too much for ~10^5 designs)"
            )

    def __reduce__(self):
        # rebuilt (input and all) once per worker process, not pickled with each design
        return (_rebuild, (type(self), tuple(sorted(self.given.items())), self.input_spec))

    @property
    def parallel(self) -> bool:  # type: ignore[override]
        return self.path == "time_domain"

    @property
    def worker_initializer(self):
        return _warm_up_worker

    @property
    def scenarios_per_design(self) -> int:
        return len(self.model.occupant_masses_kg) + 1

    def evaluate(self, x) -> np.ndarray:
        out = self.model.outputs(np.asarray(x, float), self.path)
        return np.array([out[k] for k in OUTPUT_KEYS])

    def evaluate_closed_form(self, X) -> np.ndarray:
        return self.model.static_checks_batch(X)

    @property
    def trend(self) -> tuple[str, ...]:
        # the equivalent linearisation; none when it is the true model itself
        return TREND_KEYS if self.path == "time_domain" else ()

    def evaluate_trend(self, X) -> np.ndarray:
        return self.model.linearised_batch(X)

    def evaluate_batch(self, X) -> np.ndarray | None:
        if self.path != "linearised":
            return None
        return np.array([self.evaluate(x) for x in np.atleast_2d(X)])

    def baseline_design(self) -> np.ndarray:
        return design_of(self.model.base)

    def describe(self) -> dict:
        m = self.model
        base = super().describe()
        x0 = self.baseline_design()
        return {
            "input": m.floor.describe(),
            "occupants_kg": list(m.occupant_masses_kg),
            "damping_test": {
                "mass_kg": m.damping_test.mass_kg,
                "amplitude_mm": 1e3 * m.damping_test.amplitude_m,
                "band_hz": [m.damping_test.f_low_hz, m.damping_test.f_high_hz],
            },
            "friction": "coulomb",
            "evaluation": self.path,
            "objectives": base["objectives"],
            "baseline_per_occupant": m.per_occupant(x0, self.path),
        }


@functools.lru_cache(maxsize=4)
def _rebuild(cls, items: tuple, spec: tuple) -> ComfortProblem:
    return cls.build(dict(items), spec)
