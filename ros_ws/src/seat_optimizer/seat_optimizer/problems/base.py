"""What an optimization problem declares: its outputs (objectives, then constrained
quantities), its design space and the true model that evaluates one design.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from seat_common.settings import SettingSpec

from ..fronts import non_dominated
from ..space import DesignSpace


@dataclass(frozen=True)
class Quantity:
    """One output of the true model: its JSON key, unit, a short symbol and a description."""

    name: str
    unit: str
    symbol: str
    description: str


@dataclass(frozen=True)
class Constraint:
    """A limit on one output: ``value <= limit`` (sense "<=") or ``value >= limit``."""

    quantity: Quantity
    limit: float
    sense: str = "<="
    source: str = ""
    active_rtol: float = 0.01  # within this fraction of the limit it counts as active

    def __post_init__(self):
        if self.sense not in ("<=", ">="):
            raise ValueError(f"constraint sense must be <= or >=, got {self.sense!r}")

    def violation(self, value) -> np.ndarray:
        """g <= 0 where the limit is met (pymoo's convention), same shape as `value`."""
        value = np.asarray(value, float)
        return value - self.limit if self.sense == "<=" else self.limit - value

    def report(self, value: float) -> dict:
        """{"name", "unit", "limit", "sense", "value", "met", "active", "source"} of a design."""
        g = float(self.violation(value))
        scale = max(abs(self.limit), 1e-300)
        return {
            "name": self.quantity.name,
            "unit": self.quantity.unit,
            "limit": self.limit,
            "sense": self.sense,
            "value": float(value),
            "met": bool(g <= 0.0),
            "active": bool(math.isfinite(g) and abs(g) <= self.active_rtol * scale),
            "source": self.source,
        }


class Problem(ABC):
    """An optimization problem over the seat design space (registered in `problems`).

    Subclasses set ``name`` (the `problem` setting's value), ``objectives`` (all minimised),
    optionally ``constraints`` and their own ``settings`` (added to the optimizer's table),
    and implement `from_settings`, `evaluate` and `baseline_design`. Instances are picklable:
    `evaluate` runs in process-pool workers.
    """

    name: ClassVar[str]
    summary: ClassVar[str] = ""  # one phrase for the `problem` setting's description
    settings: ClassVar[tuple[SettingSpec, ...]] = ()
    objectives: ClassVar[tuple[Quantity, ...]]
    constraints: tuple[Constraint, ...] = ()
    space: DesignSpace
    parallel: bool = False  # True: one design costs enough for a process pool to pay
    decision: ClassVar[str] = "knee"  # the decision rule `auto` stands for
    pipeline: ClassVar[str] = "improved"  # the pipeline (presets.PIPELINES) `auto` stands for
    # what too few usable samples lack: "only 3 of 30 sampled designs <invalid_hint>"
    invalid_hint: ClassVar[str] = "have finite outputs; widen the bounds"
    # outputs the problem computes in closed form (`evaluate_closed_form`): with
    # closed_forms = exact, NSGA-II sees their exact values and the surrogate models the rest
    closed_form: ClassVar[tuple[str, ...]] = ()

    @classmethod
    @abstractmethod
    def from_settings(cls, settings: Mapping) -> Problem:
        """The problem of a complete, validated optimizer settings mapping."""

    @classmethod
    def check_settings(cls, settings: Mapping) -> None:
        """Combined checks of this problem's settings; ValueError with a reason."""
        return None

    @abstractmethod
    def evaluate(self, x) -> np.ndarray:
        """The true model's outputs of one design (paper units), shape (len(outputs),)."""

    @abstractmethod
    def baseline_design(self) -> np.ndarray:
        """The design of the seat the answer is compared with."""

    @property
    def outputs(self) -> tuple[Quantity, ...]:
        """What the true model returns and the surrogate predicts: the objectives, then each
        constrained quantity that is not one of them (once, however many limits it has).
        """
        out = list(self.objectives)
        for c in self.constraints:
            if c.quantity.name not in (q.name for q in out):
                out.append(c.quantity)
        return tuple(out)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.outputs)

    @property
    def n_obj(self) -> int:
        return len(self.objectives)

    def violations(self, Y) -> np.ndarray:
        """(n, n_constraints) g values of outputs Y (n, n_outputs); g <= 0 is met."""
        Y = np.atleast_2d(np.asarray(Y, float))
        names = self.output_names
        cols = [c.violation(Y[:, names.index(c.quantity.name)]) for c in self.constraints]
        return np.column_stack(cols) if cols else np.zeros((len(Y), 0))

    def feasible(self, Y) -> np.ndarray:
        """Rows of Y whose outputs are finite and meet every constraint."""
        Y = np.atleast_2d(np.asarray(Y, float))
        ok = np.all(np.isfinite(Y), axis=1)
        if self.constraints:
            ok &= np.all(self.violations(Y) <= 0.0, axis=1)
        return ok

    def front(self, Y) -> np.ndarray:
        """Indices of the feasible, non-dominated rows of outputs Y (by the objectives),
        sorted by the first objective.
        """
        Y = np.atleast_2d(np.asarray(Y, float))
        mask = self.feasible(Y) if self.constraints else None
        return non_dominated(Y[:, : self.n_obj], mask)

    def evaluate_closed_form(self, X) -> np.ndarray:
        """(n, len(closed_form)) exact values of the `closed_form` outputs of designs X."""
        raise NotImplementedError(f"problem {self.name!r} has no closed-form outputs")

    @property
    def trend(self) -> tuple[str, ...]:
        """Outputs with a cheap physical approximation of the true model (`evaluate_trend`):
        with surrogate_trend = physical the surrogate models each one's ratio to it.
        """
        return ()

    def evaluate_trend(self, X) -> np.ndarray:
        """(n, len(trend)) physical approximations of the `trend` outputs of designs X."""
        raise NotImplementedError(f"problem {self.name!r} has no trend outputs")

    def trend_of_design(self, x) -> np.ndarray:
        """`evaluate_trend` of one design (what an executor runs per design)."""
        return np.asarray(self.evaluate_trend(np.atleast_2d(np.asarray(x, float))), float)[0]

    def evaluate_batch(self, X) -> np.ndarray | None:
        """All designs at once when the true model is vectorised (cheap enough for a
        reference front on it), else None.
        """
        return None

    @property
    def worker_initializer(self) -> Callable[[], None] | None:
        """Run once in each process-pool worker before its first design (or None)."""
        return None

    @property
    def scenarios_per_design(self) -> int:
        """True-model runs behind one evaluation (operating conditions)."""
        return 1

    def describe(self) -> dict:
        """The problem's entries at the end of the result JSON."""
        return {"objectives": {q.name: f"{q.description} [{q.unit}]" for q in self.outputs}}
