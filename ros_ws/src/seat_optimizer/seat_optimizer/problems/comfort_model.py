"""What the comfort problem computes for one seat (docs/optimizer.md, "The comfort problem").

Per occupant (ISO 7096 light and heavy test persons, self-levelling air spring), under the
floor input: SEAT (ISO 10326-1, Wk), r.m.s. and peak suspension travel. Under the ISO 7096
damping test (inert mass, floor sine at the suspension resonance): the transmissibility and
the resonance frequency. In closed form: static cushion sag and the suspension's and the
cushion's damping ratios. Worst case over the occupants.

Two paths of the same friction model: `time_domain` (seat_sim.model.simulate, the true
model) and `linearised` (Gaussian equivalent linearisation and harmonic balance,
seat_sim.linearisation: the fast path, docs/model.md 4.3-4.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seat_analysis.weighting import weight, weighting_factor
from seat_sim import air_spring, linearisation, model, scissor
from seat_sim.excitations.sine import SineDwell
from seat_sim.params import SeatParams

from ..space import SI_PER_PAPER_UNIT, seat_with
from .floor_input import FloorInput

# output order of `outputs` (the problem's objectives, then its constrained and reported
# quantities: problems/comfort.py names them)
OUTPUT_KEYS = (
    "seat",
    "travel_mm",
    "tr",
    "travel_peak_mm",
    "sag_mm",
    "zeta_suspension_min",
    "zeta_suspension_max",
    "zeta_cushion_min",
    "zeta_cushion_max",
    "f_hz",
)
# the outputs `static_checks` gives in closed form
STATIC_KEYS = (
    "sag_mm",
    "zeta_suspension_min",
    "zeta_suspension_max",
    "zeta_cushion_min",
    "zeta_cushion_max",
)
# the outputs the linearised path approximates (the trend): under the input by the
# equivalent linearisation, the damping test by harmonic balance
TREND_KEYS = ("seat", "travel_mm", "tr", "travel_peak_mm", "f_hz")
DWELL_CYCLES = 40  # damping test dwell: cycles simulated (the last half is measured)
DWELL_RAMP_CYCLES = 3
DWELL_RATE_PER_HZ = 100.0  # time-domain dwell: samples per cycle (at least the input rate)
PSD_POINTS = 1200  # linearised path: frequency grid points, log-spaced
PSD_BAND_HZ = (0.1, 80.0)


@dataclass(frozen=True, eq=False)
class DampingTest:
    """ISO 7096 damping test: inert `mass_kg` on the seat, floor displacement sine of
    `amplitude_m` swept over [f_low_hz, f_high_hz]; TR = seat / floor at the resonance.
    """

    mass_kg: float = 75.0
    amplitude_m: float = 0.02
    f_low_hz: float = 0.5
    f_high_hz: float = 4.0


@dataclass(frozen=True, eq=False)
class ComfortModel:
    """The seat around the design variables, its occupants, input and damping test."""

    base: SeatParams
    floor: FloorInput
    occupant_masses_kg: tuple[float, ...] = (52.0, 103.0)
    damping_test: DampingTest = DampingTest()
    settle_s: float = 5.0  # time-domain start-up discarded from the measures

    def __post_init__(self):
        if self.base.friction != "coulomb":
            object.__setattr__(self, "base", self.base.replace(friction="coulomb"))
        if not self.occupant_masses_kg:
            raise ValueError("at least one occupant mass is needed")
        if self.settle_s >= 0.5 * self.floor.duration_s:
            raise ValueError(
                f"the input's {self.floor.duration_s:g} s must be at least twice the "
                f"settling time {self.settle_s:g} s"
            )
        for m in (*self.occupant_masses_kg, self.damping_test.mass_kg):
            self.base.replace(load_mass=float(m))  # SeatParams validates

    def seat(self, x, load_mass: float) -> SeatParams:
        return seat_with(self.base, x).replace(load_mass=float(load_mass))

    # ----------------------------------------------------------------- closed form
    def static_checks(self, x) -> dict:
        """Sag [mm] at the heaviest occupant; damping ratios (damper and cushion alone,
        subsystem_damping_ratios) as min and max over the occupants (STATIC_KEYS).
        """
        ratios = [
            linearisation.subsystem_damping_ratios(self.seat(x, m)) for m in self.occupant_masses_kg
        ]
        sus = [r["suspension"] for r in ratios]
        cus = [r["cushion"] for r in ratios]
        heavy = self.seat(x, max(self.occupant_masses_kg))
        return {
            "sag_mm": 1e3 * linearisation.cushion_sag_m(heavy),
            "zeta_suspension_min": min(sus),
            "zeta_suspension_max": max(sus),
            "zeta_cushion_min": min(cus),
            "zeta_cushion_max": max(cus),
        }

    def static_checks_batch(self, X) -> np.ndarray:
        """`static_checks` of many designs at once, (n, len(STATIC_KEYS)) in its key order:
        the same closed forms on arrays (air_spring.stiffness_of_designs for the levelled
        spring's stiffness at each K1).
        """
        X = np.atleast_2d(np.asarray(X, float))
        k1, c1, k2, c2 = (SI_PER_PAPER_UNIT * X[:, j] for j in range(4))
        sus, cus = [], []
        for m in self.occupant_masses_kg:
            p = self.base.replace(load_mass=float(m))
            ks = scissor.equivalent_stiffness(air_spring.stiffness_of_designs(p, k1), p.l1, p.l2)
            cs = scissor.damper_equivalent_damping(c1, p.l1, p.l2, p.alpha, p.theta)
            sus.append(cs / (2.0 * np.sqrt(ks * (p.frame_mass + p.load_mass))))
            cus.append(c2 / (2.0 * np.sqrt(k2 * p.load_mass)))
        sag = 1e3 * max(self.occupant_masses_kg) * self.base.gravity / k2
        zs, zc = np.array(sus), np.array(cus)
        return np.column_stack([sag, zs.min(0), zs.max(0), zc.min(0), zc.max(0)])

    # ----------------------------------------------------------------- damping test
    def damping_test_linearised(self, x) -> tuple[float, float]:
        """(f_hz, TR) of the damping test by harmonic balance (docs/model.md 4.3)."""
        d = self.damping_test
        p = self.seat(x, d.mass_kg)
        return linearisation.sine_peak(p, d.amplitude_m, None, d.f_low_hz, d.f_high_hz)

    def damping_test_time_domain(self, x) -> tuple[float, float]:
        """(f_hz, TR): the dwell at the harmonic balance's resonance simulated on the
        friction model; TR = seat / floor r.m.s. over the settled second half.
        """
        f_res, _ = self.damping_test_linearised(x)
        d = self.damping_test
        p = self.seat(x, d.mass_kg)
        fs = max(self.floor.fs, DWELL_RATE_PER_HZ * f_res)
        duration = DWELL_CYCLES / f_res
        dwell = SineDwell(fs, f_res, d.amplitude_m, duration, DWELL_RAMP_CYCLES / f_res)
        u, _ = dwell.generate(int(round(duration * fs)))
        r = model.simulate(p, u, fs, "coulomb")
        tail = slice(len(u) // 2, None)
        tr = math.sqrt(np.mean(r.cushion_acceleration[tail] ** 2) / np.mean(u[tail] ** 2))
        return f_res, tr

    # ----------------------------------------------------------------- under the input
    def _weighted_floor_rms(self) -> float:
        cached = getattr(self, "_floor_aw", None)
        if cached is None:
            aw = weight(self.floor.record, self.floor.fs, "Wk")
            cached = float(np.sqrt(np.mean(aw[self._settled] ** 2)))
            object.__setattr__(self, "_floor_aw", cached)
        return cached

    @property
    def _settled(self) -> slice:
        return slice(int(round(self.settle_s * self.floor.fs)), None)

    def input_time_domain(self, x, load_mass: float) -> dict:
        """SEAT, r.m.s. and peak travel [mm] of one occupant, simulated under the input."""
        fl = self.floor
        r = model.simulate(self.seat(x, load_mass), fl.record, fl.fs, "coulomb")
        settled = self._settled
        aw = weight(r.cushion_acceleration, fl.fs, "Wk")[settled]
        travel = r.suspension_deflection[settled]
        return {
            "seat": float(np.sqrt(np.mean(aw**2))) / self._weighted_floor_rms(),
            "travel_mm": 1e3 * float(np.sqrt(np.mean((travel - travel.mean()) ** 2))),
            "travel_peak_mm": 1e3 * float(np.max(np.abs(travel))),
        }

    def _grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cached = getattr(self, "_psd_grid", None)
        if cached is None:
            hi = min(PSD_BAND_HZ[1], 0.5 * self.floor.fs)
            f = np.geomspace(PSD_BAND_HZ[0], hi, PSD_POINTS)
            cached = (f, self.floor.psd(f), np.abs(weighting_factor("Wk", f)))
            object.__setattr__(self, "_psd_grid", cached)
        return cached

    def input_linearised(self, x, load_mass: float) -> dict:
        """The same three numbers from the equivalent linearisation (docs/model.md 4.4);
        the peak travel is the expected largest travel over the record (Davenport).
        """
        f, g, w = self._grid()
        rr = linearisation.random_response(self.seat(x, load_mass), f, g)
        duration = self.floor.duration_s - self.settle_s
        return {
            "seat": rr.seat_value(w),
            "travel_mm": 1e3 * rr.travel_rms_m,
            "travel_peak_mm": 1e3 * rr.expected_peak_travel_m(duration),
        }

    def linearised_batch(self, X) -> np.ndarray:
        """(n, len(TREND_KEYS)): the linearised path's values of those outputs for designs
        X (worst case over the occupants, as `outputs` takes them), the peak travel at most
        the stroke (the linearisation has no end stops; in the simulation they stop it
        there).
        """
        stroke_mm = 1e3 * self.base.stroke
        rows = []
        for x in np.atleast_2d(np.asarray(X, float)):
            per = [self.input_linearised(x, m) for m in self.occupant_masses_kg]
            out = {k: max(d[k] for d in per) for k in ("seat", "travel_mm", "travel_peak_mm")}
            out["travel_peak_mm"] = min(out["travel_peak_mm"], stroke_mm)
            out["f_hz"], out["tr"] = self.damping_test_linearised(x)
            rows.append([out[k] for k in TREND_KEYS])
        return np.array(rows, float).reshape(-1, len(TREND_KEYS))

    # ----------------------------------------------------------------- all outputs
    def outputs(self, x, path: str = "time_domain") -> dict:
        """Every output (OUTPUT_KEYS) of design x, worst case over the occupants."""
        if path not in ("time_domain", "linearised"):
            raise ValueError(f"path must be time_domain or linearised, got {path!r}")
        under = self.input_time_domain if path == "time_domain" else self.input_linearised
        per = [under(x, m) for m in self.occupant_masses_kg]
        test = self.damping_test_time_domain if path == "time_domain" else None
        f_hz, tr = (test or self.damping_test_linearised)(x)
        out = {k: max(d[k] for d in per) for k in ("seat", "travel_mm", "travel_peak_mm")}
        out.update(tr=tr, f_hz=f_hz, **self.static_checks(x))
        return out

    def per_occupant(self, x, path: str = "time_domain") -> list[dict]:
        """The measures under the input for each occupant (for the result's description)."""
        under = self.input_time_domain if path == "time_domain" else self.input_linearised
        return [{"load_mass_kg": m, **under(x, m)} for m in self.occupant_masses_kg]
