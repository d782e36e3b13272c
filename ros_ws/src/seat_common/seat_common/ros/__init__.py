"""ROS shell helpers shared by every seatvib node (with samples.py, the only part of
seat_common that imports rclpy): parameters declared from SettingSpec tables, integer to
double coercion, the validate/apply parameter callbacks, diagnostics, the Jazzy main()
pattern and the node of a command-line tool (record_bag, play_bag).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Iterable, Mapping

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidNamespaceException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from ..settings import SettingSpec


def parameter_descriptor(
    name: str,
    description: str,
    unit: str,
    default,
    minimum=None,
    maximum=None,
    choices=None,
    read_only=False,
) -> ParameterDescriptor:
    """A descriptor with the unit in the description and the range as a constraint."""
    unit_text = f" [{unit}]" if unit not in ("", "-") else ""
    d = ParameterDescriptor(name=name, description=f"{description}{unit_text}", read_only=read_only)
    if choices:
        d.additional_constraints = "one of: " + ", ".join(choices)
    if isinstance(default, bool) or minimum is None or maximum is None:
        return d
    if isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=int(minimum), to_value=int(maximum), step=0)]
    else:
        d.floating_point_range = [
            FloatingPointRange(from_value=float(minimum), to_value=float(maximum), step=0.0)
        ]
    return d


def coerce_integer_overrides(node: Node, double_names: Iterable[str]) -> None:
    """`-p K1:=50000` arrives as an integer for a double parameter; convert it before the
    declaration (rclpy has no public hook that early, so this edits the override table).
    """
    overrides = getattr(node, "_parameter_overrides", {})
    for name in set(double_names) & set(overrides):
        p = overrides[name]
        if p.type_ == Parameter.Type.INTEGER:
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(p.value))


def coerce_integers(parameters: list[Parameter], double_names) -> list[Parameter]:
    """Integer values set at run time for double parameters, as doubles."""
    return [
        Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        if p.name in double_names and p.type_ == Parameter.Type.INTEGER
        else p
        for p in parameters
    ]


def declare_parameter_table(node: Node, table: dict[str, tuple]) -> set[str]:
    """Declare every (default, descriptor) of `table` on `node`, integer overrides of double
    parameters taken as doubles first; returns the names of the double parameters.
    """
    double_names = {n for n, (default, _) in table.items() if isinstance(default, float)}
    coerce_integer_overrides(node, double_names)
    for name, (default, descriptor) in table.items():
        node.declare_parameter(name, default, descriptor)
    return double_names


def stage_parameters(current: dict, parameters: list[Parameter], validate: Callable):
    """The validate half of an on-set-parameters callback (ros2/demos style: the whole set is
    checked, nothing is applied). `parameters` over `current`, then `validate(values)`,
    which returns what the post-set callback applies or raises ValueError with the reason.
    Returns (staged or None, SetParametersResult).
    """
    values = dict(current)
    for p in parameters:
        if p.name in values:
            values[p.name] = p.value
    try:
        staged = validate(values)
    except ValueError as exc:
        return None, SetParametersResult(successful=False, reason=" ".join(str(exc).split()))
    return staged, SetParametersResult(successful=True)


def status_name(node: Node, task: str) -> str:
    """`<fully qualified node name>: <task>` (diagnostic_updater's "node: task"), unique per
    node, so diagnostic_aggregator and rqt_robot_monitor keep /seat_a and /seat_b apart.
    """
    return f"{node.get_fully_qualified_name()}: {task}"


def diagnostic_array(
    node: Node, task: str, level: int, message: str, values: dict, stamp=None
) -> DiagnosticArray:
    """One DiagnosticStatus named `status_name(node, task)` (every value as a KeyValue
    string), stamped `stamp` (builtin_interfaces/Time) or else with the node clock.
    """
    status = DiagnosticStatus(
        name=status_name(node, task),
        hardware_id=node.get_fully_qualified_name(),
        level=level,
        message=message,
    )
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp if stamp is not None else node.get_clock().now().to_msg()
    return msg


def run_node(
    node_name: str, make_node: Callable[[], Node], args=None, executor_factory=None
) -> int:
    """Jazzy main(): init, build the node (a bad --ros-args value is one line and exit 1),
    spin until Ctrl-C or external shutdown, clean up. The first SIGINT/SIGTERM ends the
    spin; later ones (a terminal's Ctrl-C reaches launch and every node, then launch sends
    its own) are ignored during the clean-up, so the node exits 0 without a traceback.
    """
    try:
        return _run_node(node_name, make_node, args, executor_factory)
    except KeyboardInterrupt:  # a second Ctrl-C before the clean-up began: stopping anyway
        _ignore_stop_signals()
        rclpy.try_shutdown()
        return 0


def _run_node(node_name, make_node, args, executor_factory) -> int:
    # rclpy's handler (installed by init) shuts the context down on SIGINT/SIGTERM and then
    # calls this one: no KeyboardInterrupt thrown into whatever runs (a Task half built by
    # it printed "Exception ignored ... Future.__del__" at exit); the spin ends by shutdown
    signal.signal(signal.SIGINT, _stop_requested)
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = make_node()
        except (ParameterException, InvalidNamespaceException, ValueError) as exc:
            print(f"{node_name}: error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 1
        if executor_factory is None:
            rclpy.spin(node)
        else:
            executor = executor_factory()
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # Ctrl-C shut the context down in the middle of a callback (a publish fails): done
    finally:
        _ignore_stop_signals()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _stop_requested(signum, frame) -> None:
    """SIGINT: rclpy's own handler has shut the context down; nothing more to do here."""


def _ignore_stop_signals() -> None:
    """From here on the process is stopping: a repeated SIGINT/SIGTERM changes nothing."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)


def spec_parameter_table(specs: Mapping[str, SettingSpec]) -> dict[str, tuple]:
    """name -> (default, descriptor) for a table of SettingSpec entries."""
    return {
        name: (
            spec.default,
            parameter_descriptor(
                name,
                spec.description,
                spec.unit,
                spec.default,
                spec.minimum,
                spec.maximum,
                spec.choices,
                spec.read_only,
            ),
        )
        for name, spec in specs.items()
    }


def declare_settings(node: Node, specs: Mapping[str, SettingSpec]) -> tuple[set[str], dict]:
    """Declare every setting of `specs` as a parameter of `node` (`declare_parameter_table`);
    (the names of the double parameters, name -> current value).
    """
    double_names = declare_parameter_table(node, spec_parameter_table(specs))
    return double_names, {name: node.get_parameter(name).value for name in specs}


def watch_parameters(
    node: Node,
    double_names: set[str],
    validate: Callable[[list[Parameter]], SetParametersResult],
    apply: Callable[[list[Parameter]], None],
) -> None:
    """The parameter callbacks of a node: integers set for double parameters taken as
    doubles, then `validate` (the whole set, nothing applied), then `apply` after the set.
    """
    node.add_pre_set_parameters_callback(lambda params: coerce_integers(params, double_names))
    node.add_on_set_parameters_callback(validate)
    node.add_post_set_parameters_callback(apply)


def start_cli_node(prog: str, ros_args: list[str], node_name: str, **node_kwargs) -> Node:
    """A command-line tool's node in its own rclpy context, without signal handlers (the
    tool's StopFlag handles Ctrl-C) or parameter services; the context is shut down again
    when this raises. `stop_cli_node` ends both.
    """
    context = rclpy.Context()
    try:
        rclpy.init(
            args=[prog, *ros_args],
            context=context,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        return rclpy.create_node(
            node_name, context=context, start_parameter_services=False, **node_kwargs
        )
    except BaseException:
        rclpy.try_shutdown(context=context)
        raise


def stop_cli_node(node: Node) -> None:
    """Destroy a node of `start_cli_node` and shut its context down."""
    context = node.context
    node.destroy_node()
    rclpy.try_shutdown(context=context)
