"""Paper Table 2 from one physical seat: nine damping-level x seat-height conditions.

More: docs/modules.md (`seat_sim.table2`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.stats.qmc

from . import linearisation, rig
from .calibration import _round_sig, multistart_least_squares, tie_cushion_damping
from .params import SeatParams

LEVELS = ("min", "medium", "max")
HEIGHTS = ("min", "intermediate", "max")
RIG = {"rms_mps2": 2.0, "f_low": 0.7, "f_high": 10.0}  # peak search band of the fit

# Bounds: C1 (Eq. 16, SI), ride height (scissor angle 15-45 deg at l1 + l2 = 0.4 m),
# seat-test cushion stiffness and damping ratio (a seated load on foam).
C1_RANGE = (1.0e3, 15.0e3)
HEIGHT_RANGE = (0.105, 0.28)
K2_RANGE = (5.0e3, 2.0e5)
ZETA_RANGE = (0.1, 0.6)


@dataclass
class Table2Result:
    damper_C1: dict[str, float]  # damping level -> C1 [N s/m]
    suspension_height: dict[str, float]  # seat height level -> [m]
    shared: dict[str, float]  # K2, C2 (SI)
    cushion_damping_ratio: float
    cost: float
    rows: list[dict] = field(default_factory=list)  # per condition: exp, fit, rig, errors
    loco: list[dict] = field(default_factory=list)  # leave-one-condition-out predictions

    def mean_errors_pct(self, key: str = "rig") -> tuple[float, float]:
        """Mean |error| of TR and f: key "fit" (harmonic balance), "rig" or "loco"."""
        rows = self.loco if key == "loco" else self.rows
        k = "fit" if key == "loco" else key
        tr = np.mean([r[f"tr_err_{k}_pct"] for r in rows])
        f = np.mean([r[f"f_err_{k}_pct"] for r in rows])
        return float(tr), float(f)

    def conditions(self) -> dict[str, dict]:
        """Per condition the seat parameters that differ from the default seat."""
        out = {}
        for lv in LEVELS:
            for hv in HEIGHTS:
                out[f"{lv}_damping_{hv}_height"] = {
                    "C1": self.damper_C1[lv],
                    "suspension_height": self.suspension_height[hv],
                    **self.shared,
                }
        return out


def condition_seat(base: SeatParams, c1: float, height: float, shared: dict) -> SeatParams:
    return base.replace(C1=c1, suspension_height=height, **shared)


def peak(p: SeatParams) -> tuple[float, float]:
    """(f, TR) of the harmonic-balance response under the rig sweep."""
    return linearisation.sine_peak(
        p, rms_mps2=RIG["rms_mps2"], f_low=RIG["f_low"], f_high=RIG["f_high"]
    )


class _Problem:
    """t = [log C1_min, u_med, u_max, h_min, v_int, v_max, log K2, zeta];
    u, v in [0, 1] place each level between the one below and the upper bound (ordered).
    """

    def __init__(self, base: SeatParams, rows: list):
        self.base, self.rows = base, rows
        self.tr_exp = np.array([r[3] for r in rows], float)
        self.f_exp = np.array([r[6] for r in rows], float)
        self.lo = np.array(
            [math.log(C1_RANGE[0]), 0, 0, HEIGHT_RANGE[0], 0, 0, math.log(K2_RANGE[0])]
            + [ZETA_RANGE[0]]
        )
        self.hi = np.array(
            [math.log(C1_RANGE[1]), 1, 1, HEIGHT_RANGE[1], 1, 1, math.log(K2_RANGE[1])]
            + [ZETA_RANGE[1]]
        )

    def unpack(self, t):
        c_hi, h_hi = math.log(C1_RANGE[1]), HEIGHT_RANGE[1]
        lc = [t[0]]
        lc.append(lc[0] + t[1] * (c_hi - lc[0]))
        lc.append(lc[1] + t[2] * (c_hi - lc[1]))
        h = [t[3]]
        h.append(h[0] + t[4] * (h_hi - h[0]))
        h.append(h[1] + t[5] * (h_hi - h[1]))
        return np.exp(lc), np.array(h), math.exp(t[6]), float(t[7])

    def seats(self, t) -> list[SeatParams]:
        c1, h, k2, zeta = self.unpack(t)
        shared = self.shared(k2, zeta)
        return [
            condition_seat(self.base, c1[LEVELS.index(r[0])], h[HEIGHTS.index(r[1])], shared)
            for r in self.rows
        ]

    def shared(self, k2: float, zeta: float) -> dict:
        return {"K2": k2, "C2": tie_cushion_damping(self.base.replace(K2=k2), zeta).C2}

    def residual(self, t, keep=None) -> np.ndarray:
        idx = range(len(self.rows)) if keep is None else keep
        out = []
        try:
            seats = self.seats(t)
            for i in idx:
                f, tr = peak(seats[i])
                out += [tr / self.tr_exp[i] - 1.0, f / self.f_exp[i] - 1.0]
        except ValueError:
            return np.full(2 * len(idx), 10.0)
        return np.array(out)

    def solve(self, starts_t, keep=None):
        return multistart_least_squares(
            self.residual, starts_t, self.lo, self.hi, keep, 1e-10, 1e-12
        )

    def latin(self, n: int, seed: int) -> np.ndarray:
        sampler = scipy.stats.qmc.LatinHypercube(d=len(self.lo), seed=seed)
        return scipy.stats.qmc.scale(sampler.random(n), self.lo, self.hi)


def fit_table2(
    base: SeatParams,
    rows: list,
    starts: int = 24,
    seed: int = 0,
    rig_fs: float = 200.0,
    rig_duration_s: float | None = 120.0,
    leave_one_out: bool = False,
    loco_starts: int = 4,
) -> Table2Result:
    """Fit the nine conditions (see the module docstring); `rig_duration_s=None` skips the
    time-domain rig sweeps, `leave_one_out` adds the leave-one-condition-out refits.
    """
    problem = _Problem(base, rows)
    best = problem.solve(problem.latin(starts, seed))
    c1, h, k2, zeta = problem.unpack(best.x)
    c1 = [_round_sig(float(v)) for v in c1]
    h = [_round_sig(float(v)) for v in h]
    shared = {k: _round_sig(float(v)) for k, v in problem.shared(k2, zeta).items()}
    result = Table2Result(
        dict(zip(LEVELS, c1)),
        dict(zip(HEIGHTS, h)),
        shared,
        _round_sig(zeta),
        float(best.cost),
    )
    for i, r in enumerate(rows):
        p = condition_seat(base, c1[LEVELS.index(r[0])], h[HEIGHTS.index(r[1])], shared)
        f_x, tr_x = peak(p)
        te, fe = problem.tr_exp[i], problem.f_exp[i]
        row = {
            "damping_level": r[0],
            "seat_height": r[1],
            "C1_Ns_per_m": p.C1,
            "suspension_height_m": p.suspension_height,
            "alpha_deg": math.degrees(p.alpha),
            "K1_N_per_m": _air_spring_k1(p),
            "tr_exp": float(te),
            "f_exp_hz": float(fe),
            "tr_fit": tr_x,
            "f_fit_hz": f_x,
            "tr_err_fit_pct": 100 * abs(tr_x / te - 1),
            "f_err_fit_pct": 100 * abs(f_x / fe - 1),
            "tr_paper_sim": float(r[2]),
            "f_paper_sim_hz": float(r[5]),
        }
        if rig_duration_s:
            _, f_r, tr_r = rig.sweep_transmissibility(
                p, fs=rig_fs, duration_s=rig_duration_s, rms_mps2=RIG["rms_mps2"]
            )
            row.update(
                tr_rig=tr_r,
                f_rig_hz=f_r,
                tr_err_rig_pct=100 * abs(tr_r / te - 1),
                f_err_rig_pct=100 * abs(f_r / fe - 1),
            )
        result.rows.append(row)
    if leave_one_out:
        result.loco = _leave_one_condition_out(problem, best.x, loco_starts, seed)
    return result


def _air_spring_k1(p: SeatParams) -> float:
    from .air_spring import stiffness

    return stiffness(p)


def _leave_one_condition_out(problem: _Problem, t_full, starts: int, seed: int) -> list[dict]:
    out = []
    n = len(problem.rows)
    starts_t = np.vstack([np.asarray(t_full)[None, :], problem.latin(starts, seed + 1)])
    for i in range(n):
        keep = [j for j in range(n) if j != i]
        sol = problem.solve(starts_t, keep=keep)
        f, tr = peak(problem.seats(sol.x)[i])
        te, fe = problem.tr_exp[i], problem.f_exp[i]
        out.append(
            {
                "damping_level": problem.rows[i][0],
                "seat_height": problem.rows[i][1],
                "tr_fit": tr,
                "f_fit_hz": f,
                "tr_err_fit_pct": 100 * abs(tr / te - 1),
                "f_err_fit_pct": 100 * abs(f / fe - 1),
            }
        )
    return out
