"""The suite file: one YAML that starts the seatvib nodes (no rclpy import).

More: docs/modules.md (`seat_bringup.suite`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from seat_common.executables import find_executable
from seat_common.params_file import load_yaml, node_sections, write_params_file

NODE_LIST_KEY = "seatvib_nodes"
EXECUTABLES = {
    "simulator": "seat_sim",
    "analyzer": "seat_analysis",
    "optimizer": "seat_optimizer",
    "record_bag": "seat_bringup",
}


@dataclass
class NodeSpec:
    executable: str
    package: str
    namespace: str | None = None
    name: str | None = None
    remappings: dict[str, str] = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    arguments: list[str] = field(default_factory=list)

    def ros_args(self, params_file: str | None, extra_params: tuple[str, ...] = ()) -> list[str]:
        """`--ros-args ...` for this node (params files, later ones winning, overrides,
        namespace, remaps).
        """
        args = ["--ros-args"]
        for path in (params_file, *extra_params):
            if path:
                args += ["--params-file", path]
        for k, v in self.parameters.items():
            args += ["-p", f"{k}:={_param_text(v)}"]
        if self.namespace:
            args += ["-r", f"__ns:={self.namespace}"]
        if self.name:
            args += ["-r", f"__node:={self.name}"]
        for src, dst in self.remappings.items():
            args += ["-r", f"{src}:={dst}"]
        return args

    def command(self, params_file: str | None, extra_params: tuple[str, ...] = ()) -> list[str]:
        """The command line, the executable found as `ros2 run` does (ament index first)."""
        exe = find_executable(self.package, self.executable) or self.executable
        if self.executable == "record_bag":
            return [exe, *self.arguments]
        return [exe, *self.arguments, *self.ros_args(params_file, extra_params)]


def _param_text(value) -> str:
    """A value as `-p name:=value` text (YAML scalars, flow lists)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_param_text(v) for v in value) + "]"
    return str(value)


@dataclass
class Suite:
    nodes: list[NodeSpec]
    parameters: dict[str, dict]  # the ROS 2 params-file part: node section -> parameters

    def write_params_file(self, path: str | Path) -> None:
        write_params_file(path, self.parameters)

    def with_arguments(self, namespace: str = "", use_sim_time: bool | None = None) -> Suite:
        """The suite as the launch arguments ask: every node (and every params section
        addressed by an absolute name) pushed under `namespace`, as launch_ros'
        PushRosNamespace does; `use_sim_time` set on every node when given.
        """
        ns = check_namespace(namespace)
        nodes = []
        for n in self.nodes:
            params = dict(n.parameters)
            if use_sim_time is not None and n.executable != "record_bag":
                params["use_sim_time"] = bool(use_sim_time)
            inner = n.namespace or ""
            nodes.append(replace(n, namespace=(ns + inner) or None, parameters=params))
        sections = {
            (ns + name if name.startswith("/") and "*" not in name else name): values
            for name, values in self.parameters.items()
        }
        return Suite(nodes, sections)


def check_namespace(namespace: str) -> str:
    """'' or an absolute namespace without a trailing '/'; ValueError with the reason."""
    ns = (namespace or "").rstrip("/")
    if ns and (
        not ns.startswith("/")
        or not all(
            part and (part[0].isalpha() or part[0] == "_") and part.replace("_", "a").isalnum()
            for part in ns[1:].split("/")
        )
    ):
        raise ValueError(f"namespace '{namespace}' is not an absolute ROS name like /rig")
    return ns


def load_suite(path: str | Path) -> Suite:
    """Parse and validate a suite file; ValueError with a one-line reason."""
    path = Path(path)
    doc = load_yaml(path, "suite file")
    if not isinstance(doc, dict) or NODE_LIST_KEY not in doc:
        raise ValueError(f"suite file {path} has no '{NODE_LIST_KEY}' node list")
    raw_nodes = doc.pop(NODE_LIST_KEY)
    if not isinstance(raw_nodes, list) or not raw_nodes:
        raise ValueError(f"'{NODE_LIST_KEY}' in {path} must be a non-empty list")
    sections = node_sections(doc, f"suite file {path}") if doc else {}
    nodes = []
    for i, entry in enumerate(raw_nodes):
        if not isinstance(entry, dict) or "executable" not in entry:
            raise ValueError(f"node {i} in {path} needs an 'executable'")
        exe = entry["executable"]
        if exe not in EXECUTABLES:
            raise ValueError(
                f"node {i} in {path}: unknown executable '{exe}' (known: {', '.join(EXECUTABLES)})"
            )
        pkg = entry.get("package", EXECUTABLES[exe])
        if pkg != EXECUTABLES[exe]:
            raise ValueError(
                f"node {i} in {path}: '{exe}' is in package {EXECUTABLES[exe]}, not {pkg}"
            )
        unknown = set(entry) - {
            "package",
            "executable",
            "namespace",
            "name",
            "remappings",
            "parameters",
            "arguments",
        }
        if unknown:
            raise ValueError(f"node {i} in {path}: unknown keys {', '.join(sorted(unknown))}")
        ns = entry.get("namespace")
        if ns is not None and not str(ns).startswith("/"):
            raise ValueError(f"node {i} in {path}: namespace '{ns}' must start with '/'")
        nodes.append(
            NodeSpec(
                exe,
                pkg,
                ns,
                entry.get("name"),
                {str(k): str(v) for k, v in (entry.get("remappings") or {}).items()},
                dict(entry.get("parameters") or {}),
                [str(a) for a in (entry.get("arguments") or [])],
            )
        )
    return Suite(nodes, sections)
