"""Fit seat model parameters to measured transmissibility (paper Tables 1 and 2).

A measured table is frequencies, TR values and the excitation it was measured under.
The model side reproduces that protocol: exact |H(f)| for the linear friction modes
(a settled dwell or a slow sweep of a linear seat reads |H|), simulated sine dwells or a
replayed floor record for the `coulomb` mode. Fitting is multi-start bounded least
squares (scipy.optimize.least_squares, starts from a scipy.stats.qmc Latin hypercube) on
relative TR errors, in log-parameter space.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.stats.qmc

from . import model, rig
from .params import PARAM_SPECS, SeatParams

# Eq. 16 (manufacturer ranges; the second is C1, mislabelled C2 in the paper) in SI, and
# plausibility ranges for the other parameters a user may free.
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "K1": (20e3, 90e3),
    "C1": (1e3, 15e3),
    "K2": (10e3, 50e3),
    "C2": (100.0, 3e3),
    "frame_mass": (10.0, 40.0),
    "load_mass": (50.0, 90.0),
    "mu": (0.01, 0.5),
    "theta": (0.3, 2.8),
    "suspension_height": (0.05, 0.30),
    "presliding_displacement": (5e-5, 2e-3),
    "l2": (0.1, 0.3),
}


@dataclass
class MeasuredTable:
    """Measured transmissibility and its excitation.

    excitation: {"kind": "sine", "amplitude_m": X} (dwell per frequency),
    {"kind": "sweep"/"rms_sweep", ...} (any sweep: linear modes read |H|), or
    {"kind": "record", "floor": array, "seat": array, "fs": Hz} (from a bag).
    """

    frequency_hz: np.ndarray
    transmissibility: np.ndarray
    excitation: dict = field(default_factory=lambda: {"kind": "sine", "amplitude_m": 0.005})
    source: str = ""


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


def table_from_records(
    floor: np.ndarray, seat: np.ndarray, fs: float, frequencies_hz=None, source: str = ""
) -> MeasuredTable:
    """A measured table from floor and seat acceleration records (gravity/DC removed)."""
    curve = rig.spectral_ratio(floor, seat, fs, resolution_hz=0.1)
    if frequencies_hz is None:
        frequencies_hz = np.geomspace(0.7, min(20.0, 0.4 * fs), 30)
    f = np.asarray(frequencies_hz, float)
    tr = np.interp(f, curve.frequency_hz, curve.magnitude)
    return MeasuredTable(
        f,
        tr,
        {
            "kind": "record",
            "floor": np.asarray(floor, float),
            "seat": np.asarray(seat, float),
            "fs": fs,
        },
        source,
    )


def model_transmissibility(
    params: SeatParams, table: MeasuredTable, friction: str | None = None
) -> np.ndarray:
    """The model's TR at the table's frequencies under the table's excitation."""
    mode = friction or params.friction
    if mode in model.LINEAR_MODES:
        return np.abs(model.frequency_response(params, table.frequency_hz, mode))
    kind = table.excitation.get("kind")
    if kind == "sine":
        return rig.sine_dwell_transmissibility(
            params, table.frequency_hz, table.excitation["amplitude_m"], friction=mode
        )
    if kind == "record":
        fs = table.excitation["fs"]
        floor = table.excitation["floor"]
        res = model.simulate(params, floor, fs, mode)
        curve = rig.spectral_ratio(floor, res.cushion_acceleration, fs, resolution_hz=0.1)
        return np.interp(table.frequency_hz, curve.frequency_hz, curve.magnitude)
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


@dataclass
class CalibrationResult:
    params: SeatParams
    free: list[str]
    table: MeasuredTable
    fitted: np.ndarray
    friction: str

    @property
    def errors_pct(self) -> np.ndarray:
        return 100.0 * np.abs(self.fitted / self.table.transmissibility - 1.0)

    @property
    def mean_error_pct(self) -> float:
        return float(np.mean(self.errors_pct))

    @property
    def max_error_pct(self) -> float:
        return float(np.max(self.errors_pct))


def fit_table(
    table: MeasuredTable,
    base: SeatParams,
    free: list[str],
    bounds: dict[str, tuple[float, float]] | None = None,
    friction: str | None = None,
    starts: int = 24,
    seed: int = 0,
) -> CalibrationResult:
    """Fit `free` parameters of `base` to the table (relative TR error, least squares)."""
    mode = friction or base.friction
    bounds = {**DEFAULT_BOUNDS, **(bounds or {})}
    for name in free:
        if name not in PARAM_SPECS or PARAM_SPECS[name].choices is not None:
            raise ValueError(f"cannot fit '{name}': not a numeric seat parameter")
        if name not in bounds:
            raise ValueError(f"no fitting bounds for '{name}'; give them explicitly")
    lo = np.array([bounds[n][0] for n in free], float)
    hi = np.array([bounds[n][1] for n in free], float)
    # log space for strictly positive ranges, linear otherwise (e.g. mu from 0)
    logs = lo > 0
    tlo = np.where(logs, np.log(np.maximum(lo, 1e-300)), lo)
    thi = np.where(logs, np.log(hi), hi)

    def params_of(t):
        vals = np.where(logs, np.exp(t), t)
        return base.replace(friction=mode, **{n: float(v) for n, v in zip(free, vals)})

    def residual(t):
        try:
            p = params_of(t)
        except ValueError:
            return np.full(len(table.frequency_hz), 10.0)
        return model_transmissibility(p, table, mode) / table.transmissibility - 1.0

    sampler = scipy.stats.qmc.LatinHypercube(d=len(free), seed=seed)
    starts_t = scipy.stats.qmc.scale(sampler.random(starts), tlo, thi)
    best = None
    for t0 in starts_t:
        sol = scipy.optimize.least_squares(
            residual, t0, bounds=(tlo, thi), x_scale=(thi - tlo) / 4, diff_step=1e-4
        )
        if best is None or sol.cost < best.cost:
            best = sol
    # report to 5 significant digits (no false precision); the table is recomputed with them
    p = base.replace(
        friction=mode,
        **{n: _round_sig(float(v)) for n, v in zip(free, np.where(logs, np.exp(best.x), best.x))},
    )
    return CalibrationResult(p, list(free), table, model_transmissibility(p, table, mode), mode)


def _round_sig(value: float, digits: int = 5) -> float:
    if value == 0 or not math.isfinite(value):
        return value
    return round(value, digits - 1 - int(math.floor(math.log10(abs(value)))))


# ----------------------------------------------------------------------------- Table 2
LEVELS = ("min", "medium", "max")
HEIGHTS = ("min", "intermediate", "max")


@dataclass
class Table2Result:
    damper_C1: dict[str, float]  # damping level -> C1 [N s/m]
    suspension_height: dict[str, float]  # seat height level -> [m]
    shared: dict[str, float]
    rows: list[dict]  # per condition: exp/sim TR and f, errors

    def mean_errors_pct(self, key: str = "rig") -> tuple[float, float]:
        tr = np.mean([r[f"tr_err_{key}_pct"] for r in self.rows])
        f = np.mean([r[f"f_err_{key}_pct"] for r in self.rows])
        return float(tr), float(f)


def condition_params(base: SeatParams, c1: float, height: float, shared: dict) -> SeatParams:
    return base.replace(C1=c1, suspension_height=height, **shared)


def fit_table2(
    base: SeatParams,
    rows: list,
    shared_free: tuple[str, ...] = ("C2",),
    starts: int = 64,
    seed: int = 0,
    rig_fs: float = 200.0,
    rig_duration_s: float = 120.0,
) -> Table2Result:
    """Map the nine damping-level x seat-height conditions of Table 2 to model settings.

    Free: C1 per damping level (Eq. 16 range), the suspension height per seat-height level
    (ordered min < intermediate < max, so seat height acts through the scissor angle), and
    `shared_free` parameters common to all nine. Fitted on the exact peak (linear modes);
    then every condition is run through the simulated rig sweep (0.5-20 Hz, 2 m/s^2 r.m.s.)
    and read as a rig reads it; both are reported.
    """
    tr_exp = np.array([r[3] for r in rows], float)
    f_exp = np.array([r[6] for r in rows], float)
    lv = {k: i for i, k in enumerate(LEVELS)}
    hv = {k: i for i, k in enumerate(HEIGHTS)}
    c1_lo, c1_hi = DEFAULT_BOUNDS["C1"]
    h_lo, h_hi = 0.05, min(0.3, 0.95 * (base.l1 + base.l2))
    sh_b = [DEFAULT_BOUNDS[n] for n in shared_free]
    # t = [log C1_min, dlog C1 x2, h_min, dh x2, log shared...]: both orderings enforced
    tlo = np.array([math.log(c1_lo), 0.0, 0.0, h_lo, 0.0, 0.0] + [math.log(b[0]) for b in sh_b])
    thi = np.array([math.log(c1_hi), 1.5, 1.5, h_hi, 0.1, 0.1] + [math.log(b[1]) for b in sh_b])

    def unpack(t):
        c1 = np.exp(np.cumsum(t[:3]))
        h = np.cumsum(t[3:6])
        shared = {n: float(math.exp(v)) for n, v in zip(shared_free, t[6:])}
        return c1, h, shared

    def residual(t):
        c1, h, shared = unpack(t)
        if h[-1] > h_hi or c1[-1] > c1_hi:
            return np.full(18, 10.0)
        out = []
        for r, te, fe in zip(rows, tr_exp, f_exp):
            try:
                p = condition_params(base, c1[lv[r[0]]], h[hv[r[1]]], shared)
                f, tr = model.resonance(p)
            except ValueError:
                return np.full(18, 10.0)
            out += [tr / te - 1, f / fe - 1]
        return np.array(out)

    sampler = scipy.stats.qmc.LatinHypercube(d=len(tlo), seed=seed)
    best = None
    for t0 in scipy.stats.qmc.scale(sampler.random(starts), tlo, thi):
        sol = scipy.optimize.least_squares(residual, t0, bounds=(tlo, thi), x_scale=(thi - tlo) / 4)
        if best is None or sol.cost < best.cost:
            best = sol
    c1, h, shared = unpack(best.x)
    out_rows = []
    for r, te, fe in zip(rows, tr_exp, f_exp):
        p = condition_params(base, c1[lv[r[0]]], h[hv[r[1]]], shared)
        f_x, tr_x = model.resonance(p)
        _, f_r, tr_r = rig.sweep_transmissibility(p, fs=rig_fs, duration_s=rig_duration_s)
        out_rows.append(
            {
                "damping_level": r[0],
                "seat_height": r[1],
                "C1_Ns_per_m": float(c1[lv[r[0]]]),
                "suspension_height_m": float(h[hv[r[1]]]),
                "alpha_deg": math.degrees(p.alpha),
                "tr_exp": float(te),
                "tr_exact": tr_x,
                "tr_rig": tr_r,
                "f_exp_hz": float(fe),
                "f_exact_hz": f_x,
                "f_rig_hz": f_r,
                "tr_err_exact_pct": 100 * abs(tr_x / te - 1),
                "f_err_exact_pct": 100 * abs(f_x / fe - 1),
                "tr_err_rig_pct": 100 * abs(tr_r / te - 1),
                "f_err_rig_pct": 100 * abs(f_r / fe - 1),
                "tr_paper_sim": float(r[2]),
                "f_paper_sim_hz": float(r[5]),
            }
        )
    return Table2Result(
        {k: float(c1[i]) for k, i in lv.items()},
        {k: float(h[i]) for k, i in hv.items()},
        shared,
        out_rows,
    )
