"""Reproduce the paper's Tables 1 and 2 with the calibrated default seat: docs/calibration.md.

    nice -n 10 .venv/bin/python tools/paper_tables.py     # ~20-40 min on 2 busy cores

Table 1: `calibrate`'s default fit (the default seat), its in-sample and leave-one-out
errors from time-domain dwells (the true model), the friction effect against friction
`none`, and what Table 1 cannot decide (the mass/foam ridge, friction and presliding).
Table 2: one physical seat for the nine conditions (seat_sim.table2), fitted from two
different sets of starts, with leave-one-condition-out errors and the simulated rig sweeps.
Writes docs/calibration.md, docs/img/table1.png and config/table2_conditions.yaml.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import yaml

from seat_sim import air_spring, calibration, linearisation, model, rig, table2
from seat_sim.params import PARAM_SPECS, SeatParams, load_params_yaml, params_from_mapping

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "ros_ws/src/seat_sim/config"
PAPER = CONFIG / "paper_tables.json"  # a copy of ../shared/paper/tables.json
FREE = ["K1", "C1", "K2"]
RATIO = calibration.FOAM_DAMPING_RATIO


def pct(model_tr, measured) -> np.ndarray:
    return calibration.errors_pct(model_tr, measured)


def fit(table, base: SeatParams, free=FREE, ratio=RATIO, starts=8, **changes):
    """calibrate's fit of a variant seat: (result, leave-one-out predictions)."""
    res = calibration.fit_table(
        table, base.replace(**changes), free, starts=starts, cushion_damping_ratio=ratio
    )
    loo, _ = calibration.leave_one_out(res, starts=3)
    return res, loo


def table1_section(seat: SeatParams, tables: dict) -> tuple[list[str], dict]:
    t1 = tables["table1_suspension_sine_5mm"]
    table = calibration.read_table_csv(CONFIG / "paper_table1.csv")
    exp = table.transmissibility
    res, loo = fit(table, seat, starts=24)  # calibrate's defaults
    assert res.params == seat, "the default seat is not calibrate's default fit"
    cols = {
        "ours, friction (default)": res.fitted,
        "ours, harmonic balance": res.fitted_fast,
        "ours, leave-one-out": loo,
        "ours, none": calibration.model_transmissibility(seat.replace(friction="none"), table),
        "ours, equivalent": calibration.model_transmissibility(
            seat.replace(friction="equivalent"), table
        ),
        "paper, with friction": np.array(t1["model_with_friction"]),
        "paper, original": np.array(t1["model_without_friction"]),
    }
    lines = [
        "| f [Hz] | experimental | " + " | ".join(cols) + " |",
        "|---|---|" + "---|" * len(cols),
    ]
    for i, f in enumerate(table.frequency_hz):
        cells = [f"{v[i]:.3f} ({pct(v[i], exp[i]):.1f} %)" for v in cols.values()]
        lines.append(f"| {f:g} | {exp[i]:.2f} | " + " | ".join(cells) + " |")
    stats = {}
    row_mean, row_max = ["| mean abs error | |"], ["| max abs error | |"]
    for name, v in cols.items():
        e = pct(v, exp)
        stats[name] = {"mean_pct": float(e.mean()), "max_pct": float(e.max())}
        row_mean.append(f" {e.mean():.2f} % |")
        row_max.append(f" {e.max():.2f} % |")
    lines += ["".join(row_mean), "".join(row_max)]
    # the paper's friction effect: with minus without friction
    with_f, none = cols["ours, friction (default)"], cols["ours, none"]
    paper = np.array(t1["model_with_friction"]) - np.array(t1["model_without_friction"])
    lines += [
        "",
        "The friction effect, TR with friction minus TR without (5 mm dwells; ours: the same "
        "seat with `--friction none`):",
        "",
        "| f [Hz] | " + " | ".join(f"{f:g}" for f in table.frequency_hz) + " |",
        "|---|" + "---|" * len(exp),
        "| ours | " + " | ".join(f"{d:+.3f}" for d in with_f - none) + " |",
        "| paper | " + " | ".join(f"{d:+.2f}" for d in paper) + " |",
    ]
    return lines, stats


def table1_choices(seat: SeatParams, table) -> list[str]:
    """What Table 1 cannot decide, measured: each row is calibrate's default fit of a seat
    that differs in one fixed value."""
    free_c2 = ["K1", "C1", "K2", "C2"]
    variants = [
        ("default seat", {}, FREE, RATIO),
        ("frame_mass 17 kg", {"frame_mass": 17.0}, FREE, RATIO),
        ("frame_mass 40 kg", {"frame_mass": 40.0}, FREE, RATIO),
        ("both masses x 1.5 (40.5 / 75 kg)", {"frame_mass": 40.5, "load_mass": 75.0}, FREE, RATIO),
        ("C2 fitted too", {}, free_c2, None),
        ("C2 fitted too, frame_mass 17 kg", {"frame_mass": 17.0}, free_c2, None),
        ("mu 0.07", {"mu": 0.07}, FREE, RATIO),
        ("mu 0.15", {"mu": 0.15}, FREE, RATIO),
        ("presliding 0.5 mm", {"presliding_displacement": 5e-4}, FREE, RATIO),
        ("presliding 2 mm", {"presliding_displacement": 2e-3}, FREE, RATIO),
    ]
    lines = [
        "| seat | K1 [N/mm] | C1 [N s/mm] | K2 [N/mm] | cushion damping ratio | in-sample mean "
        "/ max | leave-one-out mean / max | friction effect 2 / 3 / 4 Hz |",
        "|---|---|---|---|---|---|---|---|",
    ]
    f = np.array([2.0, 3.0, 4.0])
    for name, changes, free, ratio in variants:
        ref = {"reference_load_mass": changes.get("load_mass", seat.load_mass)}
        res, loo = fit(table, seat, free, ratio, **changes, **ref)
        p = res.params
        e, el = res.errors_pct, pct(loo, table.transmissibility)
        d = rig.sine_dwell_transmissibility(p, f, 0.005) - rig.sine_dwell_transmissibility(
            p.replace(friction="none"), f, 0.005
        )
        zeta = linearisation.subsystem_damping_ratios(p)["cushion"]
        lines.append(
            f"| {name} | {p.K1 / 1e3:.2f} | {p.C1 / 1e3:.2f} | {p.K2 / 1e3:.2f} | {zeta:.3f} | "
            f"{e.mean():.2f} / {e.max():.2f} % | {el.mean():.2f} / {el.max():.2f} % | "
            + " / ".join(f"{x:+.2f}" for x in d)
            + " |"
        )
        print(f"table 1 variant {name}: {e.mean():.2f}/{e.max():.2f} %", flush=True)
    return lines


def table2_section(seat: SeatParams, tables: dict, starts: int):
    rows = tables["table2_seat_conditions"]["rows"]
    fits = []
    for seed in (0, 1):
        fits.append(
            table2.fit_table2(
                seat,
                rows,
                starts=starts,
                seed=seed,
                rig_duration_s=120.0 if seed == 0 else None,
                leave_one_out=seed == 0,
            )
        )
        print(f"table 2 seed {seed}: cost {fits[-1].cost:.6f}", flush=True)
    res = fits[0]
    lines = [
        "| damping | height | C1 [N s/mm] | h [mm] | alpha [deg] | K1 [N/mm] | TR exp | "
        "TR paper | TR fit | TR rig | TR LOCO | f exp [Hz] | f paper | f fit | f rig | f LOCO |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r, lo in zip(res.rows, res.loco):
        lines.append(
            f"| {r['damping_level']} | {r['seat_height']} | {r['C1_Ns_per_m'] / 1e3:.2f} | "
            f"{1e3 * r['suspension_height_m']:.1f} | {r['alpha_deg']:.1f} | "
            f"{r['K1_N_per_m'] / 1e3:.2f} | {r['tr_exp']:.3f} | {r['tr_paper_sim']:.3f} | "
            f"{r['tr_fit']:.3f} | {r['tr_rig']:.3f} | {lo['tr_fit']:.3f} | "
            f"{r['f_exp_hz']:.3f} | {r['f_paper_sim_hz']:.3f} | {r['f_fit_hz']:.3f} | "
            f"{r['f_rig_hz']:.3f} | {lo['f_fit_hz']:.3f} |"
        )
    paper_tr = np.mean([pct(r["tr_paper_sim"], r["tr_exp"]) for r in res.rows])
    paper_f = np.mean([pct(r["f_paper_sim_hz"], r["f_exp_hz"]) for r in res.rows])
    (tr_fit, f_fit), (tr_rig, f_rig), (tr_lo, f_lo) = (
        res.mean_errors_pct(k) for k in ("fit", "rig", "loco")
    )
    lines += [
        "",
        "| mean abs error | TR | f |",
        "|---|---|---|",
        f"| in-sample, harmonic balance (what is fitted) | {tr_fit:.2f} % | {f_fit:.2f} % |",
        f"| in-sample, simulated rig sweep (time domain) | {tr_rig:.2f} % | {f_rig:.2f} % |",
        f"| leave-one-condition-out (refit without it) | {tr_lo:.2f} % | {f_lo:.2f} % |",
        f"| the paper's ADAMS model | {paper_tr:.2f} % | {paper_f:.2f} % |",
        "",
        f"Deterministic: fitted from two different sets of {starts} Latin-hypercube starts "
        "(seeds 0 and 1), the fitted seat to 4 significant digits:",
        "",
        "| seed | cost | C1 min / medium / max [N s/mm] | h min / int / max [mm] | "
        "K2 [N/mm] | C2 [N s/mm] | cushion damping ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for seed, r in enumerate(fits):
        print(f"table 2 seed {seed}: {r.damper_C1} {r.suspension_height} {r.shared}", flush=True)
        lines.append(
            f"| {seed} | {r.cost:.6f} | "
            + " / ".join(f"{v / 1e3:.4g}" for v in r.damper_C1.values())
            + " | "
            + " / ".join(f"{1e3 * v:.4g}" for v in r.suspension_height.values())
            + f" | {r.shared['K2'] / 1e3:.4g} | {r.shared['C2'] / 1e3:.4g} | "
            f"{r.cushion_damping_ratio:.4g} |"
        )
    bounds = []
    if res.cushion_damping_ratio <= table2.ZETA_RANGE[0] * (1 + 1e-3):
        bounds.append(f"the cushion damping ratio at its lower bound {table2.ZETA_RANGE[0]:g}")
    c1 = list(res.damper_C1.values())
    if c1[0] == c1[1] or c1[1] == c1[2]:
        bounds.append("two damping levels on the ordering bound (equal C1)")
    lines += [
        "",
        "Ended on a bound: " + ("; ".join(bounds) if bounds else "nothing") + ".",
    ]
    return lines, res, fits


def damping_valley(seat: SeatParams, res) -> list[str]:
    """TR and f against C1 at the intermediate height, the Table 2 test (rig sweep)."""
    p = seat.replace(suspension_height=res.suspension_height["intermediate"], **res.shared)
    lines = [
        "| C1 [N s/mm] | " + " | ".join(f"{c:g}" for c in range(1, 16, 2)) + " |",
        "|---|" + "---|" * 8,
    ]
    f_row, tr_row = ["| f [Hz] |"], ["| peak TR |"]
    for c in range(1, 16, 2):
        f, tr = table2.peak(p.replace(C1=c * 1e3))
        f_row.append(f" {f:.2f} |")
        tr_row.append(f" {tr:.3f} |")
    return lines + ["".join(tr_row), "".join(f_row)]


def plot_table1(seat: SeatParams, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = calibration.read_table_csv(CONFIG / "paper_table1.csv")
    f = np.geomspace(0.5, 20, 300)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(table.frequency_hz, table.transmissibility, "ko", label="Table 1 experimental")
    ax.plot(
        f,
        linearisation.sine_response(seat, f, 0.005).transmissibility,
        "-",
        label="default seat, friction (harmonic balance, 5 mm)",
    )
    dwell = rig.sine_dwell_transmissibility(seat, table.frequency_hz, 0.005)
    ax.plot(table.frequency_hz, dwell, "s", mfc="none", label="default seat, 5 mm dwells")
    for mode, style in (("none", "--"), ("equivalent", ":")):
        ax.plot(
            f,
            np.abs(model.frequency_response(seat, f, mode)),
            style,
            label=f"same seat, friction {mode}",
        )
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("transmissibility")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def air_spring_lines(seat: SeatParams) -> list[str]:
    lines = [
        "| load [kg] | ride height [mm] | gauge pressure [bar] | volume [l] | K1 [N/mm] | "
        "suspension f_n [Hz] |",
        "|---|---|---|---|---|---|",
    ]
    for load, h in ((50.0, 0.215), (55.0, 0.215), (98.0, 0.215), (50.0, 0.17), (50.0, 0.26)):
        p = seat.replace(load_mass=load, suspension_height=h)
        st = air_spring.state(p)
        ks = model.suspension_coefficients(p)[0]
        fn = math.sqrt(ks / (p.frame_mass + p.load_mass)) / (2 * math.pi)
        lines.append(
            f"| {load:g} | {1e3 * h:.0f} | {st.gauge_pressure_pa / 1e5:.2f} | "
            f"{st.volume_m3 * 1e3:.3f} | {st.stiffness_n_per_m / 1e3:.2f} | {fn:.2f} |"
        )
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", default=str(REPO / "docs/calibration.md"))
    ap.add_argument("--conditions", default=str(CONFIG / "table2_conditions.yaml"))
    ap.add_argument("--starts", type=int, default=16, help="Table 2 starts per seed")
    args = ap.parse_args(argv)
    tables = json.loads(PAPER.read_text())
    seat = params_from_mapping(load_params_yaml(CONFIG / "default_seat.yaml"))
    table = calibration.read_table_csv(CONFIG / "paper_table1.csv")
    t1_lines, t1_stats = table1_section(seat, tables)
    print("table 1:", t1_stats["ours, friction (default)"], t1_stats["ours, leave-one-out"])
    choice_lines = table1_choices(seat, table)
    t2_lines, t2, fits = table2_section(seat, tables, args.starts)
    out = Path(args.output)
    img = out.parent / "img"
    img.mkdir(parents=True, exist_ok=True)
    plot_table1(seat, img / "table1.png")
    Path(args.conditions).write_text(
        "# Paper Table 2 conditions on the default seat (tools/paper_tables.py, seat_sim.table2).\n"
        "# Each entry overrides the default seat; run with simulate -p NAME=VALUE ...\n"
        + yaml.safe_dump(t2.conditions(), sort_keys=False)
    )
    text = "\n".join(
        [
            "# Calibration against the paper's measurements",
            "",
            "Produced by `nice -n 10 .venv/bin/python tools/paper_tables.py` from the default "
            "seat, which is itself the output of `calibrate`'s defaults:",
            "",
            "```",
            "calibrate ros_ws/src/seat_sim/config/paper_table1.csv \\",
            "  -o ros_ws/src/seat_sim/config/default_seat.yaml",
            "# = --params-file config/seat_geometry.yaml --free K1,C1,K2 \\",
            f"#   --cushion-damping-ratio {RATIO:g} --starts 24 --seed 0",
            "```",
            "",
            "`tests/test_calibration.py` recomputes the Table 1 and Table 2 numbers below.",
            "",
            "## Default seat",
            "",
            "| parameter | value | unit |",
            "|---|---|---|",
            *[f"| {k} | {v} | {PARAM_SPECS[k].unit} |" for k, v in seat.to_dict().items()],
            "",
            "## Table 1: suspension transmissibility, 5 mm sine dwell",
            "",
            "Cells: TR (|error| against the experimental value). `friction (default)`: settled "
            "time-domain dwells of the friction model (the true model, what `calibrate` "
            "reports as `in_sample`); `harmonic balance`: the frequency-domain path the fit "
            "runs on; `leave-one-out`: each point predicted (time domain) by a refit of K1, C1, "
            "K2 without it (`leave_one_out`); `none` and `equivalent`: the same seat without "
            "friction and with the paper's linear friction damping (Eq. 11, docs/model.md).",
            "",
            *t1_lines,
            "",
            "![Table 1](img/table1.png)",
            "",
            "## What Table 1 decides and what it cannot",
            "",
            "Fitted: K1, C1, K2 (C2 follows K2 at the foam's damping ratio "
            f"{RATIO:g}). Fixed, from `config/seat_geometry.yaml`: geometry, mu = 0.1, "
            "presliding 1 mm, masses 27 / 50 kg, the air spring. Each row refits the three on a "
            "seat that differs in one fixed value (leave-one-out refits too):",
            "",
            *choice_lines,
            "",
            "- **Masses and cushion damping**: Table 1 fixes the ratio of the frame mass to the "
            "load together with the cushion damping ratio, not their scale (x 1.5 on both "
            "masses scales K1, C1, K2 and leaves the errors). A lighter frame needs a less "
            "damped cushion (the `C2 fitted too` rows): with the 17 kg frame of the old default "
            "the fit wants a damping ratio far below a foam's. At 0.1 (a polyurethane foam's "
            "loss factor of 0.2, the low end of realistic) the data put the frame at about 0.54 "
            "of the load: 27 kg for 50 kg on the cushion, a typical suspended seat. Fitting C2 "
            "as well, leave-one-out loses the 10 Hz point: only that point pins the cushion's "
            "damping, so the damping ratio is a physical constant here, not a fit.",
            "- **K2** = 56.5 N/mm is above Eq. 16's 50 N/mm (the manufacturer's cushion range "
            "with a person; the Table 1 load is not a person, see Table 2's cushion).",
            "- **Friction**: mu and the presliding travel trade against K1 (stick carries part "
            "of the stiffness at small amplitude); mu = 0.1 is the slide's coefficient, and it "
            "gives the paper's friction effect at 3 and 4 Hz. At 2 Hz our effect is larger "
            "than the paper's: the frictionless seat resonates near 1.3 Hz, below the paper's "
            "original model, because stick friction, not the air spring, carries part of the "
            "stiffness at 5 mm.",
            "- **Bounds**: every fitting bound is a physical range (calibration.DEFAULT_BOUNDS); "
            "none is reached (`calibrate --json` lists `on_bound`).",
            "",
            "## The air spring at other loads and heights",
            "",
            "K1 = 21.66 N/mm is the levelled spring at the reference load (50 kg) and height "
            "(215 mm); the levelling valve sets the pressure from the load at the ride height "
            "(docs/model.md, section 5):",
            "",
            *air_spring_lines(seat),
            "",
            "## Table 2: nine conditions, one seat, rig sweep (0.5-20 Hz, 2 m/s^2 r.m.s.)",
            "",
            "Damping levels set C1 (ordered, Eq. 16's range), seat heights the ride height "
            "(ordered), which acts through the levelled air spring (pressure, volume, effective "
            "area: the K1 column) and the linkage angle alpha (damper ratio J, slider friction). "
            "Shared by all nine: the seat-test cushion (K2, its damping ratio). `fit`: the "
            "harmonic-balance peak under the sweep's amplitude (what is fitted); `rig`: the "
            "time-domain rig sweep read as a rig reads it; `LOCO`: the condition predicted by "
            "a refit of all the others. Conditions are in `config/table2_conditions.yaml`.",
            "",
            *t2_lines,
            "",
            "What this fit shows:",
            "",
            "- The seat-test cushion differs from Table 1's (documented, issue 9 allows it): "
            "the max-damping rows resonate at 3.6 Hz with TR 1.3, a heavily damped cushion "
            "mode on a nearly locked suspension, which the Table 1 load cannot give.",
            "- The min and medium damping levels: the measurements differ by under 6 % except "
            "at the max height (1.426 against 1.208), and there in the opposite direction to "
            "the min height (1.156 against 1.182). No single C1 ordering reproduces both; "
            "if the fit above makes them (nearly) equal, that is why. A likely cause not in "
            "the model: at the max height the min-damping seat's travel reaches the top end "
            "stop under the sweep.",
            "- The area gradient of the air spring is not identifiable from these data "
            "(fitted, it runs to either bound at the same cost): the seat's documented value "
            "is used.",
            "- The rig's resonance frequency is the maximum of a flat, slightly rough curve "
            "(the friction's harmonics): it can sit several per cent from the harmonic "
            "balance's while the peak TR agrees within about 1 %.",
            "",
            "## The damping valley (Section 4.1)",
            "",
            "Peak TR and resonance frequency against C1 at the intermediate height, Table 2's "
            "seat-test cushion, under the rig sweep (harmonic balance):",
            "",
            *damping_valley(seat, t2),
            "",
        ]
    )
    out.write_text(text + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
