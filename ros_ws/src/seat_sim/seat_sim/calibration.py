"""Fit seat model parameters to measured transmissibility (paper Tables 1 and 2).

A measured table is frequencies, TR values and the excitation it was measured under.
The model side reproduces that protocol: exact |H(f)| for the linear friction modes;
for the `coulomb` (friction) mode, settled time-domain sine dwells, the rig sweep or a
replayed floor record (the true model), and for sine tables the harmonic-balance response
(linearisation.sine_response) that the fit runs on. Fitting is multi-start bounded least
squares (scipy.optimize.least_squares, starts from a scipy.stats.qmc Latin hypercube) on
relative TR errors, in log-parameter space; leave-one-out refits every free parameter
without each point in turn and predicts it with the true model (docs/calibration.md).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.stats.qmc

from . import linearisation, model, rig
from .params import PARAM_SPECS, SeatParams

# Fitting bounds in SI: physical plausibility, wider than the design ranges of Eq. 16
# (K1 20-90 N/mm, C1 1-15 N s/mm, K2 10-50 N/mm, C2 0.1-3 N s/mm, which bound the
# optimizer, not what a measured seat may be). docs/calibration.md gives their sources.
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "K1": (5e3, 3e5),  # air spring: 5-300 N/mm
    "C1": (100.0, 3e4),  # seat dampers: 0.1-30 N s/mm
    "K2": (5e3, 3e5),  # foam cushion under a seated load: 5-300 N/mm
    "C2": (10.0, 5e3),
    "frame_mass": (5.0, 80.0),
    "load_mass": (20.0, 150.0),
    "mu": (0.005, 0.5),
    "theta": (0.3, 2.8),
    "suspension_height": (0.05, 0.30),
    "presliding_displacement": (2e-5, 5e-3),
    "l2": (0.1, 0.3),
    "air_spring_area_gradient": (-0.05, 0.05),
}
# The cushion damping ratio of a polyurethane foam seat cushion: loss factor 0.2 -> 0.1.
FOAM_DAMPING_RATIO = 0.1
REPORTED_DIGITS = 4  # significant digits of fitted parameters
MIN_RECORD_BINS = 8  # coherent, excited bins a record must give to be fitted
MAX_RECORD_BINS = 100  # bins of a record's table (neighbours of a Hann window correlate)


@dataclass
class MeasuredTable:
    """Measured transmissibility and its excitation.

    excitation: {"kind": "sine", "amplitude_m": X} (dwell per frequency),
    {"kind": "sweep"/"rms_sweep", ...} (any sweep: linear modes read |H|), or
    {"kind": "record", "record": Record, "settings": analysis settings, "method": spectral
    method} (an aligned record, seat_analysis.condition.record, e.g. from a bag).
    """

    frequency_hz: np.ndarray
    transmissibility: np.ndarray
    excitation: dict = field(default_factory=lambda: {"kind": "sine", "amplitude_m": 0.005})
    source: str = ""

    def subset(self, keep) -> MeasuredTable:
        """The table restricted to the points `keep` (indices or a mask); a record keeps
        its whole floor and seat series.
        """
        return MeasuredTable(
            self.frequency_hz[keep], self.transmissibility[keep], self.excitation, self.source
        )


MAX_TABLE_HZ = 100.0  # a table row above this is not a seat vibration test


def read_table_csv(path: str | Path, excitation: dict | None = None) -> MeasuredTable:
    """Read a CSV with columns frequency_hz, tr (header required; '#' lines are comments)."""
    path = Path(path)
    try:
        lines = [
            ln
            for ln in path.read_text().splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")
        ]
    except OSError as exc:
        raise ValueError(f"cannot read table {path}: {exc.strerror}") from None
    rows = list(csv.DictReader(lines))
    if not rows or not {"frequency_hz", "tr"} <= set(rows[0]):
        raise ValueError(f"table {path} needs a header with columns frequency_hz,tr")
    try:
        f = np.array([float(r["frequency_hz"]) for r in rows])
        tr = np.array([float(r["tr"]) for r in rows])
    except (TypeError, ValueError):
        raise ValueError(f"table {path} has a non-numeric frequency_hz or tr value") from None
    if np.any(f <= 0) or np.any(tr <= 0) or not np.all(np.isfinite(f * tr)):
        raise ValueError(f"table {path}: frequencies and TR values must be positive and finite")
    high = f > MAX_TABLE_HZ
    if high.any():
        raise ValueError(
            f"table {path}: frequency_hz {f[high][0]:g} is above {MAX_TABLE_HZ:g} Hz, beyond "
            "seat vibration tests (ISO 2631-1 weights 0.5-80 Hz)"
        )
    values, counts = np.unique(f, return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"table {path}: frequency_hz {values[counts > 1][0]:g} appears twice")
    return MeasuredTable(f, tr, excitation or {"kind": "sine", "amplitude_m": 0.005}, str(path))


def table_from_record(record, settings: dict | None = None, source: str = "") -> MeasuredTable:
    """A measured table from an aligned record (seat_analysis.condition.record.Record): |H1|
    of the analysis' estimator at the coherent, excited bins of its search band.
    """
    from seat_analysis.condition.record import fit_bins, spectrum_of

    spec = spectrum_of(record, settings=settings)
    keep = fit_bins(spec, settings)
    if np.count_nonzero(keep) < MIN_RECORD_BINS:
        raise ValueError(
            f"the record excites only {np.count_nonzero(keep)} coherent bins in the search "
            f"band; fitting needs {MIN_RECORD_BINS} (a broadband or swept input)"
        )
    idx = np.flatnonzero(keep)
    idx = idx[:: -(-idx.size // MAX_RECORD_BINS)]  # at most MAX_RECORD_BINS, evenly thinned
    excitation = {"kind": "record", "record": record, "settings": settings, "method": spec.method}
    return MeasuredTable(spec.frequency_hz[idx], spec.magnitude[idx], excitation, source)


def table_from_records(
    floor: np.ndarray, seat: np.ndarray, fs: float, settings: dict | None = None, source: str = ""
) -> MeasuredTable:
    """A measured table from uniform floor and seat records at fs (one continuous piece,
    means removed).
    """
    from seat_analysis.condition.record import Record

    floor = np.asarray(floor, float)
    seat = np.asarray(seat, float)
    if floor.shape != seat.shape or floor.ndim != 1:
        raise ValueError("floor and seat records must be 1-D of one length")
    rec = Record(float(fs), floor - floor.mean(), seat - seat.mean(), np.array([0]), {})
    return table_from_record(rec, settings, source)


def simulate_record(params: SeatParams, record, friction: str | None = None) -> np.ndarray:
    """The model's seat acceleration for a record's floor, each continuous piece from rest."""
    seat = np.zeros_like(record.floor)
    for piece in record.pieces():
        res = model.simulate(params, record.floor[piece], record.fs, friction)
        seat[piece] = res.cushion_acceleration
    return seat


def model_transmissibility(
    params: SeatParams, table: MeasuredTable, friction: str | None = None, fast: bool = False
) -> np.ndarray:
    """The model's TR at the table's frequencies under the table's excitation.

    `fast`: for the friction mode and a sine table, the harmonic-balance response instead
    of simulated dwells (what the fit runs on; the two agree within about 1 %).
    """
    mode = friction or params.friction
    if mode in model.LINEAR_MODES:
        return np.abs(model.frequency_response(params, table.frequency_hz, mode))
    kind = table.excitation.get("kind")
    if kind == "sine":
        amp = table.excitation["amplitude_m"]
        if fast:
            p = params.replace(friction=mode)
            return linearisation.sine_response(p, table.frequency_hz, amp).transmissibility
        return rig.sine_dwell_transmissibility(params, table.frequency_hz, amp, friction=mode)
    if kind == "record":
        from seat_analysis.condition.record import spectrum_of

        ex = table.excitation
        seat = simulate_record(params, ex["record"], mode)
        spec = spectrum_of(ex["record"], seat, ex["settings"], ex["method"])
        return np.interp(table.frequency_hz, spec.frequency_hz, spec.magnitude)
    if kind in ("sweep", "rms_sweep"):
        ex = table.excitation
        lo, hi = sorted((ex.get("f_start", 0.5), ex.get("f_end", 20.0)))
        outside = (table.frequency_hz < lo) | (table.frequency_hz > hi)
        if outside.any():
            raise ValueError(
                f"table frequency {table.frequency_hz[outside][0]:g} Hz lies outside the "
                f"sweep's {lo:g}-{hi:g} Hz"
            )
        curve, _, _ = rig.sweep_transmissibility(
            params,
            mode,
            f_start=ex.get("f_start", 0.5),
            f_end=ex.get("f_end", 20.0),
            rms_mps2=ex.get("rms_mps2", 2.0),
            duration_s=ex.get("duration_s", 120.0),
        )
        return np.interp(table.frequency_hz, curve.frequency_hz, curve.magnitude)
    raise ValueError(f"unknown excitation kind '{kind}' for calibration")


def errors_pct(model_tr, measured) -> np.ndarray:
    return 100.0 * np.abs(np.asarray(model_tr) / np.asarray(measured) - 1.0)


@dataclass
class CalibrationResult:
    params: SeatParams
    free: list[str]
    table: MeasuredTable
    fitted: np.ndarray  # the true model's TR at the table's points
    friction: str
    on_bound: list[dict] = field(default_factory=list)  # {"name", "value", "bound"}
    fitted_fast: np.ndarray | None = None  # what the fit ran on, where it differs
    cushion_damping_ratio: float | None = None

    @property
    def errors_pct(self) -> np.ndarray:
        return errors_pct(self.fitted, self.table.transmissibility)

    @property
    def mean_error_pct(self) -> float:
        return float(np.mean(self.errors_pct))

    @property
    def max_error_pct(self) -> float:
        return float(np.max(self.errors_pct))


def tie_cushion_damping(p: SeatParams, ratio: float | None) -> SeatParams:
    """C2 = 2 zeta sqrt(K2 m2): the cushion at a given damping ratio (None: unchanged)."""
    if ratio is None:
        return p
    return p.replace(C2=2.0 * ratio * math.sqrt(p.K2 * p.load_mass))


class _Fit:
    """The least-squares problem of fitting `free` parameters of `base` to a table."""

    def __init__(self, table, base, free, bounds, mode, cushion_damping_ratio):
        bounds = {**DEFAULT_BOUNDS, **(bounds or {})}
        for name in free:
            if name not in PARAM_SPECS or PARAM_SPECS[name].choices is not None:
                raise ValueError(f"cannot fit '{name}': not a numeric seat parameter")
            if name not in bounds:
                raise ValueError(f"no fitting bounds for '{name}'; give them explicitly")
        if cushion_damping_ratio is not None and "C2" in free:
            raise ValueError("C2 follows K2 at the cushion damping ratio: do not free it too")
        self.table, self.base, self.free, self.mode = table, base, list(free), mode
        self.ratio = cushion_damping_ratio
        self.bounds = {n: bounds[n] for n in free}
        lo = np.array([bounds[n][0] for n in free], float)
        hi = np.array([bounds[n][1] for n in free], float)
        # log space for strictly positive ranges, linear otherwise (e.g. mu from 0)
        self.logs = lo > 0
        self.tlo = np.where(self.logs, np.log(np.maximum(lo, 1e-300)), lo)
        self.thi = np.where(self.logs, np.log(np.maximum(hi, 1e-300)), hi)
        self.fast = mode not in model.LINEAR_MODES and table.excitation.get("kind") == "sine"

    def values(self, t) -> np.ndarray:
        return np.where(self.logs, np.exp(t), t)

    def params(self, t, digits: int | None = None) -> SeatParams:
        vals = self.values(t)
        if digits:
            vals = [_round_sig(float(v), digits) for v in vals]
        p = self.base.replace(friction=self.mode, **{n: float(v) for n, v in zip(self.free, vals)})
        p = tie_cushion_damping(p, self.ratio)
        if digits and self.ratio is not None:
            p = p.replace(C2=_round_sig(p.C2, digits))
        return p

    def residual(self, t, keep=None) -> np.ndarray:
        table = self.table if keep is None else self.table.subset(keep)
        try:
            p = self.params(t)
        except ValueError:
            return np.full(len(table.frequency_hz), 10.0)
        tr = model_transmissibility(p, table, self.mode, fast=self.fast)
        return tr / table.transmissibility - 1.0

    def solve(self, starts_t, keep=None):
        return multistart_least_squares(
            self.residual, starts_t, self.tlo, self.thi, keep, 1e-12, 1e-14, gtol=1e-12
        )

    def to_t(self, p: SeatParams) -> np.ndarray:
        """The free parameters of a seat in the fit's coordinates."""
        v = np.array([getattr(p, n) for n in self.free], float)
        return np.where(self.logs, np.log(np.maximum(v, 1e-300)), v)

    def latin_starts(self, n: int, seed: int) -> np.ndarray:
        sampler = scipy.stats.qmc.LatinHypercube(d=len(self.free), seed=seed)
        return scipy.stats.qmc.scale(sampler.random(n), self.tlo, self.thi)

    def on_bound(self, p: SeatParams) -> list[dict]:
        out = []
        for name, (lo, hi) in self.bounds.items():
            v = getattr(p, name)
            for bound in (lo, hi):
                if abs(v - bound) <= 1e-3 * max(abs(bound), 1e-12):
                    out.append({"name": name, "value": v, "bound": bound})
        return out


def fit_table(
    table: MeasuredTable,
    base: SeatParams,
    free: list[str],
    bounds: dict[str, tuple[float, float]] | None = None,
    friction: str | None = None,
    starts: int = 24,
    seed: int = 0,
    cushion_damping_ratio: float | None = None,
    from_base: bool = False,
) -> CalibrationResult:
    """Fit `free` parameters of `base` to the table (relative TR error, least squares).

    cushion_damping_ratio: C2 follows K2 (and m2) at this damping ratio instead of being
    fixed or fitted (a foam's loss factor, not a free parameter). from_base: start from
    `base`'s own values too (before the `starts` Latin-hypercube starts).
    """
    mode = friction or base.friction
    problem = _Fit(table, base, free, bounds, mode, cushion_damping_ratio)
    starts_t = problem.latin_starts(starts, seed) if starts else np.empty((0, len(free)))
    if from_base:
        starts_t = np.vstack([problem.to_t(base)[None, :], starts_t])
    if not len(starts_t):
        raise ValueError("no start: give starts >= 1 or from_base")
    best = problem.solve(starts_t)
    # 4 significant digits (no false precision: a table of 10 points fixes the optimum to
    # about 1e-4, and different starts agree there); the table is recomputed with them
    p = problem.params(best.x, digits=REPORTED_DIGITS)
    fast = model_transmissibility(p, table, mode, fast=True) if problem.fast else None
    return CalibrationResult(
        p,
        list(free),
        table,
        model_transmissibility(p, table, mode),
        mode,
        problem.on_bound(p),
        fast,
        cushion_damping_ratio,
    )


def leave_one_out(
    result: CalibrationResult,
    bounds: dict[str, tuple[float, float]] | None = None,
    starts: int = 6,
    seed: int = 0,
) -> tuple[np.ndarray, list[SeatParams]]:
    """(TR predicted at each point by a refit without it, the refitted seats).

    Every free parameter is refitted on the other points (from the full fit and `starts`
    Latin-hypercube starts); the held-out point is predicted with the true model.
    """
    t = result.table
    n = len(t.frequency_hz)
    base = result.params
    problem = _Fit(t, base, result.free, bounds, result.friction, result.cushion_damping_ratio)
    t_full = problem.to_t(base)
    starts_t = np.vstack([t_full[None, :], problem.latin_starts(starts, seed)])
    predicted, seats = np.empty(n), []
    for k in range(n):
        keep = np.arange(n) != k
        sol = problem.solve(starts_t, keep=keep)
        p = problem.params(sol.x)
        predicted[k] = model_transmissibility(p, t.subset([k]), result.friction)[0]
        seats.append(p)
    return predicted, seats


def multistart_least_squares(
    residual, starts_t, lo, hi, keep, tol: float, margin: float, **options
):
    """The best scipy least_squares fit of `residual(t, keep=keep)` in the box [lo, hi] over
    several starts (a later one replaces the best when its cost is lower by > `margin`);
    `tol` is xtol and ftol, `options` go to least_squares.
    """
    best = None
    for t0 in starts_t:
        sol = scipy.optimize.least_squares(
            residual,
            np.clip(t0, lo, hi),
            bounds=(lo, hi),
            x_scale=(hi - lo) / 4,
            diff_step=1e-5,
            xtol=tol,
            ftol=tol,
            kwargs={"keep": keep},
            **options,
        )
        if best is None or sol.cost < best.cost - margin:
            best = sol
    return best


def _round_sig(value: float, digits: int = REPORTED_DIGITS) -> float:
    if value == 0 or not math.isfinite(value):
        return value
    return round(value, digits - 1 - int(math.floor(math.log10(abs(value)))))
