"""The `optimize` CLI: small configs, outputs, determinism, one-line errors, nothing partial.

The installed executable runs as a subprocess where its real behaviour matters (exit codes,
stdout/stderr, files); the quick error cases call main() in-process.
"""

import copy
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from seat_optimizer import cli_optimize, plots

pytestmark = pytest.mark.unit

OPTIMIZE = str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "optimize")
SMALL = {
    "problem": "paper",
    "samples": 12,
    "ga_population": 10,
    "ga_generations": 5,
    "bp_epochs": 50,
    "accuracy_seeds": 2,
    "cv_folds": 3,
    "cv_repeats": 1,
    "holdout_samples": 10,
    "nsga_population": 12,
    "nsga_generations": 5,
    "verify_points": 8,
}
SCHEMA_KEYS = {
    "config",
    "samples",
    "surrogate",
    "pareto_front",
    "selected",
    "baseline",
    "hypervolume",
    "timing_s",
    "sample_points",
}
DESIGN_KEYS = ("K1_N_per_mm", "C1_Ns_per_mm", "K2_N_per_mm", "C2_Ns_per_mm")


def _ros_params_file(path: Path, values: dict, node="optimizer") -> Path:
    lines = [f"{node}:", "  ros__parameters:"]
    lines += [f"    {k}: {json.dumps(v)}" for k, v in values.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def _plain_file(path: Path, values: dict) -> Path:
    path.write_text("".join(f"{k}: {json.dumps(v)}\n" for k, v in values.items()))
    return path


def _numbers(result: dict) -> dict:
    """The result without the wall-clock timings (everything else must repeat exactly)."""
    result = copy.deepcopy(result)
    result.pop("timing_s")
    result["hypervolume"].pop("reference_compute_s", None)
    return result


@pytest.fixture(scope="module")
def small_config(tmp_path_factory):
    return _ros_params_file(tmp_path_factory.mktemp("cfg") / "small.yaml", SMALL)


@pytest.fixture(scope="module")
def cli_run(small_config, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    proc = subprocess.run(
        [
            OPTIMIZE,
            "--config",
            str(small_config),
            "--json",
            str(out / "res" / "opt.json"),
            "--plot",
            str(out / "opt.png"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return proc, out


@pytest.mark.ros
def test_cli_writes_json_and_plot(cli_run):
    proc, out = cli_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # not a terminal: no progress bar
    assert proc.stdout.startswith("optimize: selected K1=")
    result = json.loads((out / "res" / "opt.json").read_text())
    assert set(result) >= SCHEMA_KEYS
    assert result["config"]["samples"] == 12 and result["samples"] == 12
    assert {"r2", "mae", "rmse"} <= set(result["surrogate"]["tr"])
    assert set(DESIGN_KEYS) <= set(result["selected"]["params"])
    assert {*DESIGN_KEYS, "tr", "f_hz"} <= set(result["pareto_front"][0])
    assert len(result["sample_points"]) == 12
    png = (out / "opt.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000
    assert sorted(p.name for p in out.rglob("*")) == ["opt.json", "opt.png", "res"]


@pytest.mark.ros
def test_same_seed_same_numbers(cli_run, small_config, tmp_path):
    _, out = cli_run
    first = json.loads((out / "res" / "opt.json").read_text())
    a, b, c = (tmp_path / n for n in ("a.json", "b.json", "c.json"))
    assert (
        cli_optimize.main(
            ["--config", str(small_config), "--seed", "0", "--json", str(a), "--quiet"]
        )
        == 0
    )
    assert (
        cli_optimize.main(
            ["--config", str(small_config), "-p", "seed=0", "--json", str(b), "--quiet"]
        )
        == 0
    )
    assert (
        cli_optimize.main(
            ["--config", str(small_config), "--seed", "7", "--json", str(c), "--quiet"]
        )
        == 0
    )
    ra, rb, rc = (json.loads(p.read_text()) for p in (a, b, c))
    assert _numbers(ra) == _numbers(rb) == _numbers(first)  # other process, same numbers
    assert rc["config"]["seed"] == 7
    assert rc["selected"]["params"] != ra["selected"]["params"]


def test_overrides_plain_config_and_improved(tmp_path, capsys):
    cfg = _plain_file(tmp_path / "plain.yaml", {**SMALL, "samples": 10})
    out = tmp_path / "r.json"
    assert (
        cli_optimize.main(
            [
                "--config",
                str(cfg),
                "-p",
                "nsga_generations=3",
                "-p",
                "decision=asf",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    res = json.loads(out.read_text())
    assert res["samples"] == 10 and res["config"]["nsga_generations"] == 3
    assert res["selected"]["rule"] == "asf"
    assert capsys.readouterr().out.startswith("optimize: selected")
    # --improved: the GP pipeline with infill; the file's and -p values win
    assert (
        cli_optimize.main(
            [
                "--improved",
                "--config",
                str(cfg),
                "-p",
                "infill_rounds=2",
                "-p",
                "infill_points=3",
                "-p",
                "verify_points=6",
                "-p",
                "gp_restarts=0",
                "--json",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    res = json.loads(out.read_text())
    assert res["config"]["surrogate"] == "gp" and res["config"]["samples"] == 10
    assert res["config"]["infill_rounds"] == 2 and len(res["infill"]) == 2


@pytest.mark.ros
def test_plot_curves_match_the_result(cli_run):
    _, out = cli_run
    result = json.loads((out / "res" / "opt.json").read_text())
    c = plots.transmissibility_curves(result)
    assert c["frequency_hz"][0] == pytest.approx(0.5) and c["frequency_hz"][-1] == 20.0
    sim = result["selected"]["simulated"]
    for key, tr, f in (
        ("before", result["baseline"]["tr"], result["baseline"]["f_hz"]),
        ("after", sim["tr"], sim["f_hz"]),
    ):
        i = int(np.argmax(c[key]))
        assert c[key][i] == pytest.approx(tr, rel=2e-3)
        assert c["frequency_hz"][i] == pytest.approx(f, rel=1e-2)


def _one_error_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("optimize: error: "), text
    return lines[0]


@pytest.mark.ros
def test_bad_flag_exits_2_with_one_line(tmp_path):
    proc = subprocess.run(
        [OPTIMIZE, "--no-such-flag", "--json", str(tmp_path / "x.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    _one_error_line(proc.stderr)
    assert proc.stdout == "" and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "case, expected",
    [
        ({"file": {"no_such_setting": 1}}, "unknown optimizer setting 'no_such_setting'"),
        ({"file": {"ga_population": 10000, "samples": 10000}}, "GA's batched tensor"),
        ({"file": {"surrogate": "svm"}}, "surrogate must be one of"),
        ({"text": "samples: [1, 2\n"}, "is not valid YAML"),
        ({"missing": True}, "cannot read config"),
        ({"p": ["nsga_population=10000000"]}, "nsga_population"),
        ({"p": ["samples=many"]}, "samples must be a number"),
        ({"p": ["samples"]}, "-p expects NAME=VALUE"),
        ({"p": ["bogus=1"]}, "unknown setting 'bogus'"),
        ({"p": ["seed=3"], "seed": "4"}, "seed is given both"),
        ({"p": ["f_low_hz=30"]}, "f_low_hz (30) must be below f_high_hz"),
    ],
)
def test_bad_config_exits_1_with_one_line_and_writes_nothing(tmp_path, capsys, case, expected):
    out = tmp_path / "out"
    argv = ["--json", str(out / "r.json"), "--plot", str(out / "r.png")]
    cfg = tmp_path / "cfg.yaml"
    if "file" in case:
        _plain_file(cfg, {**SMALL, **case["file"]})
        argv += ["--config", str(cfg)]
    if "text" in case:
        cfg.write_text(case["text"])
        argv += ["--config", str(cfg)]
    if case.get("missing"):
        argv += ["--config", str(tmp_path / "missing.yaml")]
    for item in case.get("p", []):
        argv += ["-p", item]
    if "seed" in case:
        argv += ["--seed", case["seed"]]
    assert cli_optimize.main(argv) == 1
    captured = capsys.readouterr()
    assert expected in _one_error_line(captured.err)
    assert captured.out == ""
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == (["cfg.yaml"] if cfg.exists() else [])


def test_unwritable_output_fails_before_the_run(tmp_path, capsys, small_config):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert (
        cli_optimize.main(["--config", str(small_config), "--json", str(blocker / "r.json")]) == 1
    )
    assert "is not a directory" in _one_error_line(capsys.readouterr().err)
    assert (
        cli_optimize.main(
            [
                "--config",
                str(small_config),
                "--json",
                str(tmp_path / "a"),
                "--plot",
                str(tmp_path / "a"),
            ]
        )
        == 1
    )
    assert "name the same file" in _one_error_line(capsys.readouterr().err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_the_pipeline_follows_the_problem_unless_told_otherwise(tmp_path):
    def config(*argv):
        return cli_optimize.configure(cli_optimize.build_parser().parse_args(list(argv)))

    default = config("--input", "EM3")  # the comfort problem: GP + infill
    assert (default.problem, default.surrogate, default.infill_rounds) == ("comfort", "gp", 6)
    assert config("--improved") == default.replace(pipeline="improved")  # kept: the default
    paper = config("--problem", "paper")  # the paper's pipeline (Table 3)
    assert (paper.surrogate, paper.samples, paper.infill_rounds, paper.verify_points) == (
        "gabp",
        30,
        0,
        50,
    )
    assert config("--problem", "paper", "--improved").surrogate == "gp"
    assert config("--problem", "paper", "-p", "surrogate=gp").samples == 30  # one-shot GP
    assert config("--problem", "paper", "-p", "samples=20").samples == 20  # -p wins
    assert config("-p", "pipeline=paper").surrogate == "gabp"  # GA-BP on the comfort problem
    file = _plain_file(tmp_path / "paper.yaml", {"problem": "paper"})
    assert config("--config", str(file)).surrogate == "gabp"
    assert config("--config", str(file), "--improved").surrogate == "gp"
