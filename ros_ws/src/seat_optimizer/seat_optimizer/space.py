"""The design space: x = [K1 N/mm, C1 N s/mm, K2 N/mm, C2 N s/mm] (paper Section 5.2, Eq. 16).

K1 the air spring, C1 the damper (Eq. 16 labels its range "C2"; it is C1), K2/C2 the cushion.
Designs are in the paper's units throughout this package; `to_si` converts to the model's.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from seat_sim.params import SeatParams

DESIGN_VARIABLES = ("K1", "C1", "K2", "C2")
# keys of a design in the JSON outputs (the paper's units, the unit in the key)
DESIGN_KEYS = ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")
PAPER_UNITS = ("N/mm", "N s/mm", "N/mm", "N s/mm")
SI_PER_PAPER_UNIT = 1000.0  # N/mm -> N/m and N s/mm -> N s/m
# Eq. 16 (manufacturer ranges), paper units
PAPER_BOUNDS = ((20.0, 90.0), (1.0, 15.0), (10.0, 50.0), (0.1, 3.0))


@dataclass(frozen=True)
class DesignSpace:
    """Box bounds of x = [K1, C1, K2, C2] in the paper's units (N/mm, N s/mm)."""

    lower: tuple[float, float, float, float] = tuple(b[0] for b in PAPER_BOUNDS)
    upper: tuple[float, float, float, float] = tuple(b[1] for b in PAPER_BOUNDS)

    def __post_init__(self):
        lo, hi = np.asarray(self.lower, float), np.asarray(self.upper, float)
        if lo.shape != (4,) or hi.shape != (4,):
            raise ValueError("design bounds need 4 lower and 4 upper values (K1, C1, K2, C2)")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("design bounds must be finite")
        for name, unit, a, b in zip(DESIGN_VARIABLES, PAPER_UNITS, lo, hi):
            if not 0.0 < a < b:
                raise ValueError(
                    f"{name} bounds must satisfy 0 < min < max [{unit}], got {a:g}..{b:g}"
                )

    @property
    def n_var(self) -> int:
        return len(self.lower)

    @property
    def xl(self) -> np.ndarray:
        return np.asarray(self.lower, float)

    @property
    def xu(self) -> np.ndarray:
        return np.asarray(self.upper, float)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.xl, self.xu

    def to_unit(self, x) -> np.ndarray:
        """Paper units -> [0, 1]^4."""
        return (np.asarray(x, float) - self.xl) / (self.xu - self.xl)

    def from_unit(self, u) -> np.ndarray:
        """[0, 1]^4 -> paper units."""
        return self.xl + np.asarray(u, float) * (self.xu - self.xl)

    def contains(self, x, tol: float = 1e-9) -> np.ndarray:
        u = self.to_unit(np.atleast_2d(x))
        return np.all((u >= -tol) & (u <= 1 + tol), axis=-1)

    def latin_hypercube(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n designs by Latin hypercube sampling (scipy.stats.qmc, one stratum per design
        and variable, random position inside it), shape (n, 4), paper units.
        """
        from scipy.stats import qmc  # imported here: pool workers do not need it

        if n < 1:
            raise ValueError(f"need at least one sample, got {n}")
        # the generator is `rng` from SciPy 1.15 on, `seed` before (apt's SciPy 1.11)
        key = "rng" if "rng" in inspect.signature(qmc.LatinHypercube).parameters else "seed"
        return self.from_unit(qmc.LatinHypercube(d=self.n_var, **{key: rng}).random(n))


def to_si(x) -> np.ndarray:
    """Paper units (N/mm, N s/mm) -> SI (N/m, N s/m), same shape."""
    return np.asarray(x, float) * SI_PER_PAPER_UNIT


def design_of(params: SeatParams) -> np.ndarray:
    """The design vector (paper units) of a seat."""
    return np.array([params.K1, params.C1, params.K2, params.C2], float) / SI_PER_PAPER_UNIT


def seat_with(base: SeatParams, x) -> SeatParams:
    """`base` with K1, C1, K2, C2 replaced by design x (paper units)."""
    k1, c1, k2, c2 = (float(v) for v in to_si(x))
    return base.replace(K1=k1, C1=c1, K2=k2, C2=c2)


def design_dict(x) -> dict:
    """{"K1_N_per_mm": ..., "C1_Ns_per_mm": ..., ...} of one design."""
    return {k: float(v) for k, v in zip(DESIGN_KEYS, np.asarray(x, float))}


def design_from_dict(d: dict) -> np.ndarray:
    return np.array([float(d[k]) for k in DESIGN_KEYS])


def design_si(x) -> dict[str, float]:
    """{"K1": ..., "C1": ..., "K2": ..., "C2": ...} of one design in SI (N/m, N s/m)."""
    return {k: float(v) for k, v in zip(DESIGN_VARIABLES, to_si(x))}


def space_from_settings(s) -> DesignSpace:
    """The box of the optimizer settings' K1..C2 bounds."""
    return DesignSpace(
        (s["K1_min_N_per_mm"], s["C1_min_Ns_per_mm"], s["K2_min_N_per_mm"], s["C2_min_Ns_per_mm"]),
        (s["K1_max_N_per_mm"], s["C1_max_Ns_per_mm"], s["K2_max_N_per_mm"], s["C2_max_Ns_per_mm"]),
    )
