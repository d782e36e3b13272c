"""Suite files, the bringup launcher and the launch files."""

import ast
import subprocess
from pathlib import Path

import pytest

from seat_bringup import suite

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "ros_ws/src/seat_bringup"
SUITES = sorted(  # the suite files of config/ (the others are plain params files)
    p for p in (PKG / "config").glob("*.yaml") if suite.NODE_LIST_KEY in p.read_text()
)


@pytest.mark.parametrize("path", SUITES, ids=[p.name for p in SUITES])
def test_shipped_suite_files_load_and_name_real_executables(path):
    s = suite.load_suite(path)
    for node in s.nodes:
        cmd = node.command("params.yaml")
        assert Path(cmd[0]).name == node.executable
    # every params section addresses a node the list starts
    names = {f"{n.namespace or ''}/{n.name or n.executable}" for n in s.nodes}
    assert set(s.parameters) <= names | {"/**"}


def test_node_spec_builds_ros_args():
    spec = suite.NodeSpec(
        "analyzer",
        "seat_analysis",
        "/seat_b",
        None,
        {"floor/imu": "/vehicle/floor"},
        {"update_rate_hz": 5.0, "method": "welch"},
    )
    args = spec.ros_args("p.yaml")
    assert args[:3] == ["--ros-args", "--params-file", "p.yaml"]
    assert "update_rate_hz:=5.0" in args and "method:=welch" in args
    assert "__ns:=/seat_b" in args and "floor/imu:=/vehicle/floor" in args


@pytest.mark.parametrize(
    "text,needle",
    [
        ("a: 1\n", "seatvib_nodes"),
        ("seatvib_nodes: []\n", "non-empty"),
        ("seatvib_nodes:\n  - executable: rm\n", "unknown executable"),
        ("seatvib_nodes:\n  - executable: simulator\n    namespace: seat\n", "must start"),
        ("seatvib_nodes:\n  - executable: simulator\n    package: seat_analysis\n", "package"),
        ("seatvib_nodes:\n  - executable: simulator\n/x:\n  foo: 1\n", "ros__parameters"),
    ],
)
def test_bad_suite_files_are_refused(tmp_path, text, needle):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(ValueError, match=needle):
        suite.load_suite(p)


@pytest.mark.ros
def test_bringup_dry_run_and_bad_file(tmp_path):
    done = subprocess.run(
        ["bringup", str(PKG / "config/two_seats.yaml"), "--dry-run"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 4 and sum("__ns:=/seat_b" in line for line in lines) == 2
    (tmp_path / "user.yaml").write_text("/**:\n  ros__parameters:\n    rate: 200.0\n")
    pushed = subprocess.run(
        ["bringup", str(PKG / "config/two_seats.yaml"), "--dry-run", "--namespace", "/rig"]
        + ["--use-sim-time", "true", "--params-file", str(tmp_path / "user.yaml")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert pushed.returncode == 0, pushed.stderr
    lines = pushed.stdout.strip().splitlines()
    assert sum("__ns:=/rig/seat_b" in line for line in lines) == 2
    assert all("use_sim_time:=true" in line and "user.yaml" in line for line in lines)
    bad = subprocess.run(
        ["bringup", str(tmp_path / "missing.yaml")], capture_output=True, text=True, timeout=30
    )
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "launch", sorted((PKG / "launch").glob("*.launch.py")), ids=lambda p: p.name
)
def test_launch_files_parse_and_reference_existing_files(launch):
    tree = ast.parse(launch.read_text())
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in funcs
    referenced = 0
    for call in ast.walk(tree):
        # os.path.join(share, "config"|"launch", NAME): NAME must ship in the package
        if isinstance(call, ast.Call) and getattr(call.func, "attr", "") == "join":
            consts = [a.value for a in call.args if isinstance(a, ast.Constant)]
            if len(consts) == 2 and consts[0] in ("config", "launch"):
                assert (PKG / consts[0] / consts[1]).exists(), consts
                referenced += 1
    assert referenced >= 1
    for node in ast.walk(tree):  # executables named in Node(...) are the package's
        if (
            isinstance(node, ast.keyword)
            and node.arg == "executable"
            and isinstance(node.value, ast.Constant)
        ):
            assert node.value.value in suite.EXECUTABLES


def test_launch_arguments_push_the_namespace_and_set_sim_time():
    s = suite.load_suite(PKG / "config/two_seats.yaml")
    pushed = s.with_arguments("/rig/", use_sim_time=True)
    assert [n.namespace for n in pushed.nodes] == ["/rig/seat_a"] * 2 + ["/rig/seat_b"] * 2
    assert set(pushed.parameters) == {"/rig" + name for name in s.parameters}
    assert pushed.parameters["/rig/seat_b/simulator"]["K1"] == 45740.0
    assert all(n.parameters["use_sim_time"] is True for n in pushed.nodes)
    same = s.with_arguments("", None)
    assert same.parameters == s.parameters and same.nodes == s.nodes
    cmd = pushed.nodes[0].command("p.yaml", ("/abs/user.yaml",))
    i = cmd.index("/abs/user.yaml")
    assert cmd[i - 1] == "--params-file" and cmd.index("p.yaml") < i  # the user's file wins
    for bad in ("rig", "/rig//x", "/9rig", "/ri-g"):
        with pytest.raises(ValueError, match="namespace"):
            s.with_arguments(bad)
