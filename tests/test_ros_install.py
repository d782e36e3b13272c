"""The suite as a ROS 2 user runs it: `colcon build`, then the installed executables found
through the ament index, with a plain interpreter (not .venv's) and only the install space
and the ROS libraries on the paths (BRIEF.md: LD_LIBRARY_PATH from the ros_*.libs folders,
_ROS_WHEELS_BOOTSTRAP_COMPLETE=1, PYTHONPATH and AMENT_PREFIX_PATH).

There is no `ros2` CLI, launch or launch_ros on this machine: `ros2 launch` is emulated as
launch does it (each node of the suite started from `<prefix>/lib/<pkg>/<exe>` with the
arguments launch_ros gives, all in one process group; a terminal's Ctrl-C reaches the whole
group, then launch sends SIGINT to each node again) and the launch files are checked
statically (tests/test_bringup.py and the argument checks here).
"""

import ast
import os
import signal
import subprocess
import sys
import sysconfig
import textwrap
import time
from pathlib import Path

import pytest
from waiting import wait_until

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws/src"
PACKAGES = ("seat_common", "seat_sim", "seat_analysis", "seat_optimizer", "seat_bringup")
VENV = Path(sys.prefix)
SITE = Path(sysconfig.get_paths()["purelib"])  # the ROS wheels, numpy, scipy, ...
PLAIN_PYTHON = Path(getattr(sys, "_base_executable", sys.executable))
SUITE_NODES = ("/seat/simulator", "/seat/analyzer")
SIGTERM_TIMEOUT_S = SIGKILL_TIMEOUT_S = 5.0  # launch's ExecuteProcess defaults


def plain_env(extra_pythonpath=()) -> dict:
    """The environment of a ROS install: no venv on PATH, the ROS libraries found as
    BRIEF.md says, `extra_pythonpath` first on PYTHONPATH.
    """
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONHOME")}
    env["PATH"] = os.pathsep.join(
        p for p in env.get("PATH", "").split(os.pathsep) if p and not p.startswith(str(VENV))
    )
    libs = [str(d) for d in sorted(SITE.glob("ros_*.libs"))]
    env["LD_LIBRARY_PATH"] = os.pathsep.join([*libs, env.get("LD_LIBRARY_PATH", "")]).strip(
        os.pathsep
    )
    env["_ROS_WHEELS_BOOTSTRAP_COMPLETE"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([*map(str, extra_pythonpath), str(SITE)])
    env.pop("AMENT_PREFIX_PATH", None)
    return env


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """A `colcon build` install space of the workspace, built by the plain interpreter (so
    the executables' shebang is not .venv's), and the environment that uses it.
    """
    assert PLAIN_PYTHON.is_file() and not PLAIN_PYTHON.is_relative_to(VENV), PLAIN_PYTHON
    base = tmp_path_factory.mktemp("rosinstall")
    build = subprocess.run(
        [
            str(PLAIN_PYTHON),
            "-m",
            "colcon",
            "--log-base",
            str(base / "log"),
            "build",
            "--base-paths",
            str(SRC),
            "--build-base",
            str(base / "build"),
            "--install-base",
            str(base / "install"),
        ],
        cwd=base,
        env=plain_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    prefix = base / "install"
    env = plain_env(sorted(prefix.glob("*/lib/python3.*/site-packages")))
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(str(prefix / p) for p in PACKAGES)
    return prefix, env


def run_plain(env, code: str, timeout=120) -> str:
    done = subprocess.run(
        [str(PLAIN_PYTHON), "-c", textwrap.dedent(code)],
        env=env,
        cwd="/",
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_the_install_space_is_what_the_plain_interpreter_imports(install):
    prefix, env = install
    out = run_plain(
        env,
        f"""
        import sys, seat_common, seat_sim, seat_bringup
        print(seat_common.__file__); print(seat_sim.__file__); print(seat_bringup.__file__)
        assert not any(p.startswith({str(VENV)!r} + "/bin") for p in sys.path)
        """,
    )
    for line in out.split():
        assert Path(line).is_relative_to(prefix), line


def test_every_config_file_resolves_inside_the_install_space(install):
    prefix, env = install
    names = {
        pkg: sorted(p.name for p in (SRC / pkg / "config").glob("*"))
        for pkg in PACKAGES
        if (SRC / pkg / "config").is_dir()
    }
    assert names["seat_sim"] and names["seat_bringup"]
    out = run_plain(
        env,
        f"""
        from seat_common.resources import config_path
        for pkg, files in {names!r}.items():
            for name in files:
                print(config_path(pkg, name))
        """,
    )
    paths = out.split()
    assert len(paths) == sum(map(len, names.values()))
    for path in paths:
        assert Path(path).is_relative_to(prefix) and "/share/" in path, path


def test_every_settings_file_is_read_from_the_install_space(install):
    prefix, env = install
    files = [
        (".".join(path.parent.relative_to(SRC / pkg).parts), path.name)
        for pkg in PACKAGES
        for path in sorted((SRC / pkg / pkg).rglob("*.yaml"))
    ]
    assert len(files) > 10
    out = run_plain(
        env,
        f"""
        from importlib import resources
        import seat_analysis.analysis, seat_optimizer.pipeline, seat_sim.simulation
        for package, name in {files!r}:
            print(resources.files(package) / name)
        """,
    )
    paths = out.split()
    assert len(paths) == len(files)
    for path in paths:
        assert Path(path).is_relative_to(prefix) and Path(path).is_file(), path


def test_executables_are_found_through_the_ament_index(install):
    prefix, env = install
    out = run_plain(
        env,
        """
        from seat_common.executables import find_executable
        from seat_bringup.suite import EXECUTABLES
        for exe, pkg in sorted(EXECUTABLES.items()):
            print(find_executable(pkg, exe))
        """,
    )
    from seat_bringup.suite import EXECUTABLES

    expected = [str(prefix / pkg / "lib" / pkg / exe) for exe, pkg in sorted(EXECUTABLES.items())]
    assert out.split() == expected
    shebang = Path(expected[0]).read_text().splitlines()[0]
    assert str(VENV) not in shebang, shebang


class DiagnosticsProbe:
    """The /diagnostics status names seen (a node in the test's own venv)."""

    def __init__(self):
        import threading

        from background_node import BackgroundNode
        from diagnostic_msgs.msg import DiagnosticArray

        self.names: set[str] = set()
        self.lock = threading.Lock()
        self.bg = BackgroundNode("install_probe")
        self.bg.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, 50)
        self.bg.start()

    def _on(self, msg):
        with self.lock:
            self.names.update(s.name for s in msg.status)

    def seen(self, names) -> bool:
        with self.lock:
            return set(names) <= self.names

    def close(self):
        self.bg.close()


def _expected_statuses():
    return {f"{n}: {n.rsplit('/', 1)[1]}" for n in SUITE_NODES}


def _assert_clean(returncode, output, who):
    assert returncode == 0, f"{who} exited with {returncode}: {output[-3000:]}"
    assert "Traceback" not in output and "KeyboardInterrupt" not in output, output[-3000:]


def test_installed_bringup_starts_its_nodes_and_ctrl_c_ends_them_cleanly(install, tmp_path):
    prefix, env = install
    exe = prefix / "seat_bringup/lib/seat_bringup/bringup"
    suite = prefix / "seat_bringup/share/seat_bringup/config/suite.yaml"
    log = (tmp_path / "bringup.log").open("w+")
    proc = subprocess.Popen(
        [str(exe), str(suite)], env=env, stdout=log, stderr=log, process_group=0, cwd=tmp_path
    )
    probe = DiagnosticsProbe()
    try:
        wait_until(
            lambda: probe.seen(_expected_statuses()) or proc.poll() is not None,
            120,
            "the simulator's and the analyzer's diagnostics",
        )
        assert proc.poll() is None, "bringup ended early"
        os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C
        proc.wait(timeout=30)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    log.seek(0)
    text = log.read()
    assert "started" in text and str(prefix) in text, text[-2000:]
    _assert_clean(proc.returncode, text, "bringup")


def test_ros2_launch_emulated_every_node_finishes_cleanly_on_ctrl_c(install, tmp_path):
    """As `ros2 launch seat_bringup suite.launch.py` would run the installed suite: launch
    and its nodes share the terminal's process group; Ctrl-C reaches all of them and launch
    then sends SIGINT to each node; launch escalates to SIGTERM after 5 s and to SIGKILL 5 s
    later, so each node must have finished ('process has finished cleanly': exit 0, no
    traceback) before the SIGKILL.
    """
    prefix, env = install
    code = f"""
        from seat_bringup.suite import load_suite
        s = load_suite({str(prefix / "seat_bringup/share/seat_bringup/config/suite.yaml")!r})
        s.write_params_file({str(tmp_path / "params.yaml")!r})
        for n in s.nodes:
            print(" ".join(n.command({str(tmp_path / "params.yaml")!r})))
        """
    commands = [line.split() for line in run_plain(env, code).splitlines()]
    assert [Path(c[0]).parent for c in commands] == [
        prefix / "seat_sim/lib/seat_sim",
        prefix / "seat_analysis/lib/seat_analysis",
    ]
    procs, logs = [], []
    probe = DiagnosticsProbe()
    try:
        for cmd in commands:
            logs.append((tmp_path / f"{Path(cmd[0]).name}.log").open("w+"))
            group = {"process_group": procs[0].pid if procs else 0}
            procs.append(subprocess.Popen(cmd, env=env, stdout=logs[-1], stderr=logs[-1], **group))
        wait_until(
            lambda: probe.seen(_expected_statuses()) or any(p.poll() is not None for p in procs),
            120,
            "the simulator's and the analyzer's diagnostics",
        )
        assert all(p.poll() is None for p in procs), "a node ended early"
        os.killpg(procs[0].pid, signal.SIGINT)  # the terminal
        for p in procs:  # launch's own SIGINT to each process
            p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + SIGTERM_TIMEOUT_S
        for p in procs:  # then, as launch does, SIGTERM after 5 s and SIGKILL 5 s later
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            p.wait(timeout=SIGKILL_TIMEOUT_S)
    finally:
        probe.close()
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    for cmd, p, log in zip(commands, procs, logs, strict=True):
        log.seek(0)
        _assert_clean(p.returncode, log.read(), Path(cmd[0]).name)


@pytest.mark.unit
def test_launch_files_declare_the_arguments_ros_users_expect():
    launch = SRC / "seat_bringup/launch"
    for path, needed in (
        ("suite.launch.py", {"suite", "namespace", "use_sim_time", "params_file"}),
        ("two_seats.launch.py", {"namespace", "use_sim_time", "params_file"}),
    ):
        tree = ast.parse((launch / path).read_text())
        declared = {
            call.args[0].value
            for call in ast.walk(tree)
            if isinstance(call, ast.Call)
            and getattr(call.func, "id", "") == "DeclareLaunchArgument"
            and call.args
            and isinstance(call.args[0], ast.Constant)
        }
        passed = {  # names declared in a loop over a tuple constant
            elt.value
            for node in ast.walk(tree)
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Tuple)
            for elt in node.value.elts
            if isinstance(elt, ast.Constant)
        }
        assert needed <= declared | passed, (path, needed - declared - passed)
