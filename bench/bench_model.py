"""Model speed: the time-domain models at 1 kHz and one frequency-domain evaluation.

The linear modes are also timed against scipy.signal.lfilter running the same
discretised (first-order-hold) system in the same run, producing the same output
histories (cushion and frame acceleration, suspension and cushion deflection, velocity,
force); the ratio lfilter_time / our_time is printed (target >= 0.5). The friction model
(coulomb, the default) is reported as a multiple of real time (target >= 1000x). The
frequency-domain path of the friction model (seat_sim.linearisation) is timed per
evaluation against the optimizer's budget of 5 ms: SEAT under ISO 7096 EM3 (Gaussian
linearisation, 600-point spectrum), a 5 mm Table 1 curve (harmonic balance, 10 points) and
the rig-sweep peak (sine_peak). Best of --repeat runs each.

    .venv/bin/python bench/bench_model.py [--seconds 600] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.signal

from seat_analysis.weighting import weighting_response
from seat_sim import linearisation, model
from seat_sim.excitations import BandLimitedRandom, iso7096_target_psd
from seat_sim.params import SeatParams


def best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def output_matrices(p: SeatParams, mode: str):
    """C, D of the 8 reported outputs of state x = [z1, z2, z1', z2'] and input a0."""
    ks, cs = model.suspension_coefficients(p, mode)
    m1, m2, K2, C2 = p.frame_mass, p.load_mass, p.K2, p.C2
    cushion_force = np.array([K2, -K2, C2, -C2])
    ext = np.array([ks, 0.0, cs, 0.0])
    C = np.vstack(
        [
            cushion_force / m2,
            (-ext - cushion_force) / m1,
            [-1, 0, 0, 0],
            [0, 0, -1, 0],
            -ext,
            [1, -1, 0, 0],
            [0, 0, 1, -1],
            cushion_force,
        ]
    )
    return C, np.zeros(8)


def lfilter_baseline(p: SeatParams, mode: str, fs: float):
    """Transfer functions of the same FOH-discretised system, one per output."""
    A, B = model.state_space(p, mode)
    Phi, Ga, Gb = model._foh_matrices(A, B, 1.0 / fs)
    # xi[k] = x[k] - Gb u[k] turns the FOH recursion into a standard discrete system
    Bd = (Phi @ Gb + Ga)[:, None]
    C, D = output_matrices(p, mode)
    filters = []
    for i in range(C.shape[0]):
        b, a = scipy.signal.ss2tf(Phi, Bd, C[i : i + 1], [[C[i] @ Gb + D[i]]])
        filters.append((b[0], a))
    return filters


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=600.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    fs = 1000.0
    n = int(args.seconds * fs)
    seat = SeatParams()
    floor, _ = BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=1).generate(n)
    print(f"{args.seconds:g} s of floor input at {fs:g} Hz, best of {args.repeat}")
    for mode in ("none", "equivalent"):
        model.simulate(seat, floor[:100], fs, mode)  # compile
        ours = best_time(lambda m=mode: model.simulate(seat, floor, fs, m), args.repeat)
        filters = lfilter_baseline(seat, mode, fs)
        base = best_time(
            lambda f=filters: [scipy.signal.lfilter(b, a, floor) for b, a in f], args.repeat
        )
        ref = model.simulate(seat, floor, fs, mode).cushion_acceleration
        b, a = filters[0]
        agree = np.max(np.abs(scipy.signal.lfilter(b, a, floor) - ref)) / np.max(np.abs(ref))
        print(
            f"{mode:>10}: {args.seconds / ours:10.0f} x real time; lfilter (8 outputs) "
            f"{args.seconds / base:10.0f} x; ratio lfilter_time/ours = {base / ours:.2f} "
            f"(target >= 0.5); outputs agree to {agree:.1e}"
        )
    model.simulate(seat, floor[:100], fs, "coulomb")
    ours = best_time(lambda: model.simulate(seat, floor, fs, "coulomb"), args.repeat)
    print(f"{'coulomb':>10}: {args.seconds / ours:10.0f} x real time (target >= 1000)")
    frequency_domain(seat, args.repeat)
    return 0


def frequency_domain(seat: SeatParams, repeat: int, budget_s: float = 5e-3) -> None:
    """One evaluation of each frequency-domain path, best of `repeat` x 20 calls."""
    f = np.geomspace(0.2, 80.0, 600)
    psd = iso7096_target_psd("EM3", f)
    wk = np.abs(weighting_response("Wk", f))
    table1 = np.arange(1.0, 11.0)
    cases = {
        "SEAT under EM3 (Gaussian)": lambda: linearisation.random_response(seat, f, psd).seat_value(
            wk
        ),
        "Table 1 curve (harmonic balance)": lambda: linearisation.sine_response(
            seat, table1, 0.005
        ),
        "rig-sweep peak (sine_peak)": lambda: linearisation.sine_peak(seat, rms_mps2=2.0),
    }
    print("frequency-domain path of the friction model, one evaluation:")
    for name, fn in cases.items():
        fn()
        t = best_time(lambda fn=fn: [fn() for _ in range(20)], repeat) / 20
        print(f"{name:>34}: {t * 1e3:7.2f} ms, {t / budget_s:.2f} of the 5 ms budget")


if __name__ == "__main__":
    raise SystemExit(main())
