"""The bench's reference front (seat_optimizer.reference): NSGA-II with an archive, then the
epsilon-constraint polish, on a constrained two-objective problem whose Pareto front is
known in closed form.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pytest

from seat_optimizer import reference as ref
from seat_optimizer.nsga import nsga_settings
from seat_optimizer.problems import Constraint, Problem, Quantity
from seat_optimizer.settings import default_settings
from seat_optimizer.space import DesignSpace

pytestmark = pytest.mark.unit

Q = Quantity("q", "1", "q", "the second unit coordinate")
FLOOR = 0.4  # q >= FLOOR: the unconstrained optimum (0.3) is cut off, the limit is active
SHIFT = (FLOOR - 0.3) ** 2  # what the active limit costs each objective


@dataclass(frozen=True, eq=False)
class Lens(Problem):
    """f1 = t^2 + h, f2 = (1 - t)^2 + h with t the first unit coordinate and h the squared
    distance of the others from 0.3; q (the second) >= 0.4. The front: h = SHIFT,
    sqrt(f1 - SHIFT) + sqrt(f2 - SHIFT) = 1.
    """

    name: ClassVar[str] = "lens_test"
    objectives: ClassVar[tuple[Quantity, ...]] = (
        Quantity("f1", "1", "f1", "first"),
        Quantity("f2", "1", "f2", "second"),
    )
    space: DesignSpace = field(default_factory=DesignSpace)

    @property
    def constraints(self):  # type: ignore[override]
        return (Constraint(Q, FLOOR, ">=", "a test's limit"),)

    @classmethod
    def from_settings(cls, settings):
        return cls()

    def evaluate(self, x) -> np.ndarray:
        u = self.space.to_unit(x)
        h = float(np.sum((u[1:] - 0.3) ** 2))
        return np.array([u[0] ** 2 + h, (1 - u[0]) ** 2 + h, u[1]])

    def evaluate_batch(self, X):
        return np.array([self.evaluate(x) for x in np.atleast_2d(X)])

    def baseline_design(self) -> np.ndarray:
        return self.space.from_unit(np.full(4, 0.5))


def true_front(n: int = 4001) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)
    return np.column_stack([t**2 + SHIFT, (1 - t) ** 2 + SHIFT])


F_BASE = np.array([0.8, 0.8])  # the reference point: the front's ends lie beyond it


@pytest.fixture(scope="module")
def built():
    problem = Lens()
    nsga = nsga_settings(default_settings(), 20, 20)
    return problem, ref.reference_front(problem, nsga, 7, [5, 10, 20], F_BASE, levels=16)


def test_reference_front_converges_to_the_true_front(built):
    _, front = built
    hv = ref.baseline_hypervolume(F_BASE)
    exact = hv(true_front())
    gens, evals, hvs = zip(*front.nsga)
    assert gens == (5, 10, 20) and all(np.diff(evals) > 0) and all(np.diff(hvs) >= 0)
    nsga_only = hvs[-1]
    assert nsga_only < 0.99 * exact  # 400 designs of NSGA-II are not the front
    got = hv(front.Y[:, :2])
    assert exact * (1 - 1.5e-3) <= got <= exact * (1 + 1e-9)
    # the steps are recorded: two polish passes (16, then 32 levels per objective, each
    # improving on the front at a quarter of its 2 x levels at least: how many is decided
    # at a 1e-9 margin, so it moves with OpenBLAS's thread count, 19 / 34 on two, 15 / 26
    # on one), three densify rounds; the gains fall off, the last is small
    steps = front.passes
    assert [s[0] for s in steps] == [0, 1, 2, "densify 1", "densify 2", "densify 3"]
    assert steps[1][3] >= 2 * 16 / 4 and steps[2][3] >= 2 * 32 / 4
    gains = [b[2] / a[2] - 1 for a, b in itertools.pairwise(steps)]
    assert all(g >= 0 for g in gains) and gains[-1] < 1e-3 and gains[-1] < gains[0] / 10
    # every front design meets the limit; inside the box the hypervolume counts (what the
    # polish works on) each lies on the true front
    assert np.all(front.Y[:, 2] >= FLOOR - 1e-9)
    F = front.Y[:, :2] - SHIFT
    inner = np.all(F > 1e-6, axis=1) & np.all(front.Y[:, :2] <= F_BASE, axis=1)
    assert inner.sum() > 500
    assert np.all(np.sqrt(F[inner, 0]) + np.sqrt(F[inner, 1]) < 1.0 + 5e-3)
    assert len(front.archive) >= evals[-1]


def test_dominated_share_measures_what_a_front_adds(built):
    _, front = built
    hv = ref.baseline_hypervolume(F_BASE)
    F = front.Y[:, :2]
    assert ref.dominated_share(F, F[::2], hv) == pytest.approx(0.0, abs=1e-12)
    assert ref.dominated_share(F, F + 0.01, hv) == pytest.approx(0.0, abs=1e-12)
    assert ref.dominated_share(F, F - 0.01, hv) > 0.01
    assert ref.dominated_share(F, true_front(), hv) < 2e-3


def test_archive_front_equals_the_plain_filter():
    problem = Lens()
    rng = np.random.default_rng(3)
    X = problem.space.from_unit(rng.random((400, 4)))
    archive = ref.Archive()
    archive.add(X, problem.evaluate_batch(X))
    archive.add(X[:50], problem.evaluate_batch(X[:50]))  # duplicates
    _, Yf = archive.front(problem)
    Y = np.array(archive.Y)
    plain = problem.front(Y)
    assert np.array_equal(Yf, Y[plain])
    assert np.all(Yf[:, 2] >= FLOOR)
