"""seat_common: the one settings schema and the one ROS 2 params file reader/writer."""

import math
import re

import pytest

from seat_common import params_file as pf
from seat_common.settings import (
    SettingSpec,
    check_setting,
    load_specs,
    merge_settings,
    parse_overrides,
    parse_setting,
)
from seat_sim.params import PARAM_SPECS, SeatParams

pytestmark = pytest.mark.unit

SPECS = {
    s.name: s
    for s in (
        SettingSpec("rate", 500.0, "Hz", "sample rate", 50.0, 2000.0),
        SettingSpec("seed", 0, "-", "seed", 0, 10),
        SettingSpec("loop", True, "-", "loop"),
        SettingSpec("kind", "a", "-", "kind", choices=("a", "b")),
    )
}


@pytest.mark.parametrize(
    "text,value",
    [
        ("4.0e4", 40000.0),  # YAML 1.2 float, a string for PyYAML (YAML 1.1)
        ("1e4", 10000.0),
        ("40000", 40000),
        ("0x10", 16),  # strtol base 0, as rcl
        ("010", 8),
        ("-2.5", -2.5),
        (".inf", math.inf),
        ("-.Inf", -math.inf),
        ("yes", True),
        ("Off", False),
        ("true", True),
        ("null", "null"),  # rcl has no null: a string
        ("1_000", "1_000"),
        ("equivalent", "equivalent"),
    ],
)
def test_plain_scalars_are_typed_as_rcl_types_them(text, value):
    assert pf.scalar_value(text) == value
    assert type(pf.scalar_value(text)) is type(value)
    assert pf.scalar_value(text, quoted=True) == text


def test_reader_sections_wildcards_namespaces_and_errors(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    K1: 4.0e4\n    name: 'yes'\n    group: {inner: 3}\n"
        "/seat/simulator:\n  ros__parameters: {rate: 1000, K1: 5.0e4}\n"
        "rig:\n  analyzer:\n    ros__parameters:\n      resolution_hz: 0.1\n"
    )
    sim = pf.load_ros_parameters(path, "simulator")
    assert sim == {"K1": 50000.0, "name": "yes", "group.inner": 3, "rate": 1000}
    assert pf.load_ros_parameters(path, "/seat/simulator") == sim
    analyzer = pf.load_ros_parameters(path, "analyzer")
    assert analyzer["resolution_hz"] == 0.1 and "rate" not in analyzer
    assert set(pf.node_sections(pf.load_yaml(path), "p")) == {
        "/**",
        "/seat/simulator",
        "/rig/analyzer",
    }
    for text, words in [
        ("x: [1, 2\n", "is not valid YAML"),
        ("/**:\n  K1: 1\n", "has no ros__parameters"),
        ("/**:\n  ros__parameters:\n    K1:\n", "'K1' has no value"),
        ("/**:\n  ros__parameters:\n    v: [1, 2.5]\n", "one scalar type"),
        ("- 1\n", "no node sections"),
        ("/**:\n  ros__parameters:\n    K1: 1.0\n    K1: 2.0\n", r"duplicate key 'K1' \(line 4\)"),
    ]:
        path.write_text(text)
        with pytest.raises(ValueError, match=words):
            pf.load_ros_parameters(path, "simulator")
    with pytest.raises(ValueError, match="cannot read params file"):
        pf.load_ros_parameters(tmp_path / "missing.yaml")


def test_writer_round_trips_strings_rcl_would_retype(tmp_path):
    values = {"a": "yes", "b": "4e4", "c": "", "d": 1e-6, "e": "equivalent", "f": 3, "g": True}
    path = tmp_path / "out.yaml"
    pf.write_params_file(path, {"/**": values}, header="made by a test")
    assert path.read_text().startswith("# made by a test\n")
    assert pf.load_ros_parameters(path, "any") == values


def test_settings_check_parse_merge():
    assert merge_settings({"rate": 1000, "seed": 3}, SPECS, "test") == {
        "rate": 1000.0,
        "seed": 3,
        "loop": True,
        "kind": "a",
    }
    assert isinstance(merge_settings({"rate": 1000}, SPECS, "test")["rate"], float)
    for name, value, words in [
        ("rate", 10.0, "below its minimum"),
        ("seed", 1.5, "must be an integer"),
        ("loop", 1, "true or false"),
        ("kind", "c", "must be one of a, b"),
        ("nope", 1, "unknown setting 'nope'"),
    ]:
        with pytest.raises(ValueError, match=words):
            check_setting(name, value, SPECS)
    assert parse_setting("loop", "False", SPECS) is False
    assert parse_overrides(["rate=700", "kind=b"], SPECS) == {"rate": 700.0, "kind": "b"}
    with pytest.raises(ValueError, match="given twice"):
        parse_overrides(["seed=1", "seed=2"], SPECS)


SETTINGS_FILE = """\
rate:
  type: double
  default: 500.0
  unit: Hz
  description: sample rate
  minimum: 50.0
  maximum: 2000.0
seed: {type: int, default: 0, unit: '-', description: seed, minimum: 0, maximum: 10}
loop: {type: bool, default: true, unit: '-', description: loop}
kind: {type: string, default: a, unit: '-', description: kind}
"""


def test_settings_files_are_specs_and_their_faults_name_file_and_setting(tmp_path, monkeypatch):
    package = tmp_path / "settings_file_package"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "specs.yaml").write_text(SETTINGS_FILE)
    monkeypatch.syspath_prepend(str(tmp_path))
    specs = load_specs("settings_file_package", "specs.yaml", {"kind": {"choices": ("a", "b")}})
    assert specs == SPECS and list(specs) == list(SPECS)
    assert type(specs["seed"].maximum) is int and specs["kind"].choices == ("a", "b")
    where = "settings file settings_file_package/bad.yaml"
    for text, computed, words in [
        ("- x", None, f"{where} must map setting names to their fields"),
        ("x: 3", None, f"{where}, setting 'x' must be a mapping of its fields"),
        ("x: {default: 1.0, unit: Hz, description: d}", None, "type must be one of bool, int"),
        (
            "x: {type: double, default: 1, unit: Hz, description: d}",
            None,
            "default 1 is not a double",
        ),
        (
            "x: {type: int, default: 1, unit: '-', description: d, min: 0}",
            None,
            "unknown field(s) min",
        ),
        ("x: {type: int, default: 1, unit: '-'}", None, "setting 'x': no description"),
        ("x: {type: int, default: 1, unit: 1, description: d}", None, "unit must be a string"),
        (
            "x: {type: int, default: 1, unit: '-', description: d, maximum: ten}",
            None,
            "maximum must",
        ),
        (
            "x: {type: string, default: z, unit: '-', description: d, choices: [x, y]}",
            None,
            "quote",
        ),
        ("x: {type: int, unit: '-', description: d}", {"x": {"default": 1}}, None),
        ("x: {type: int, default: 1, unit: '-', description: d}", {"x": {"default": 2}}, "in code"),
        (
            "x: {type: int, default: 1, unit: '-', description: d}",
            {"y": {"default": 2}},
            "no setting y",
        ),
    ]:
        (package / "bad.yaml").write_text(text + "\n")
        if words is None:
            assert load_specs("settings_file_package", "bad.yaml", computed)["x"].default == 1
            continue
        with pytest.raises(ValueError, match=re.escape(words)):
            load_specs("settings_file_package", "bad.yaml", computed)


def test_seat_defaults_come_from_the_one_table():
    assert SeatParams().to_dict() == {name: spec.default for name, spec in PARAM_SPECS.items()}


def test_staged_outputs_files_and_directories_all_or_nothing(tmp_path):
    from seat_common.cli import CliError, StagedOutputs

    old = tmp_path / "bag"
    old.mkdir()
    (old / "old.txt").write_text("old")
    removed = []

    def remove(path):
        removed.append(path)
        for p in path.iterdir():
            p.unlink()
        path.rmdir()

    targets = {"output": old, "json": tmp_path / "new" / "s.json"}
    outputs = StagedOutputs(targets, directories={"output": remove})
    outputs.reserve()
    outputs.tmp("output").mkdir()
    (outputs.tmp("output") / "new.txt").write_text("new")
    outputs.write_text("json", "{}")
    outputs.discard()  # nothing written, the created folder removed, the old bag kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"] and not removed
    outputs = StagedOutputs(targets, directories={"output": remove})
    outputs.reserve()
    outputs.tmp("output").mkdir()
    (outputs.tmp("output") / "new.txt").write_text("new")
    outputs.write_text("json", "{}")
    outputs.commit()
    assert removed == [old] and [p.name for p in old.iterdir()] == ["new.txt"]
    assert (tmp_path / "new" / "s.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "new"]
    with pytest.raises(CliError, match="name the same file"):
        StagedOutputs({"json": tmp_path / "x", "csv": tmp_path / "x"})


@pytest.mark.ros
def test_seat_common_imports_rclpy_only_in_seat_common_ros():
    import subprocess
    import sys

    code = (
        "import sys, pkgutil, importlib, seat_common, seat_common.bag\n"
        "for pkg in (seat_common, seat_common.bag):\n"
        "    for m in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + '.'):\n"
        "        if m.name != 'seat_common.ros':\n"
        "            importlib.import_module(m.name)\n"
        "print('rclpy' in sys.modules, sum(n.startswith('seat_common.') for n in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    ros_loaded, modules = out.stdout.split()
    assert ros_loaded == "False" and int(modules) >= 9  # every module but seat_common.ros


@pytest.mark.ros
def test_simulate_reads_yaml_1_2_numbers_as_the_node_does(tmp_path):
    import json
    import subprocess
    from pathlib import Path

    params = tmp_path / "seat.yaml"
    params.write_text("/**:\n  ros__parameters:\n    K1: 4.0e4\n    rate: 1e3\n")
    simulate = Path(__file__).resolve().parents[1] / ".venv" / "bin" / "simulate"
    run = subprocess.run(
        [simulate, "--params-file", params, "--duration", "1", "--json", tmp_path / "s.json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads((tmp_path / "s.json").read_text())["sample_rate_hz"] == 1000.0
