"""What every eneat_ros node shares: topic names, QoS, parameters from config dataclasses,
and a main() that starts and stops a node cleanly.

Topic names are relative, so `--ros-args -r __ns:=/run1` moves a whole run.
"""
from __future__ import annotations

import dataclasses
import signal
import sys
from typing import Any, Callable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

REQUESTS = "eneat/evaluation_requests"
RESULTS = "eneat/evaluation_results"
WORKER_STATUS = "eneat/worker_status"
POPULATION_STATS = "eneat/population_stats"
CHAMPION = "eneat/champion"

# Work traffic: reliable, deep enough that a burst of a generation's requests is never dropped.
WORK_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
# State a late joiner needs (latest stats, current champion): latched.
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
HEARTBEAT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class NodeExit(Exception):
    """Raised inside a node to end the process with `code` (0: the job is done)."""

    def __init__(self, code: int, message: str = ""):
        super().__init__(message)
        self.code = code


def declare(node: Node, name: str, default: Any, description: str) -> Any:
    """Declare a typed parameter (its type is the default's) and return its value."""
    if isinstance(default, tuple):
        default = list(default)
    try:
        return node.declare_parameter(name, default, ParameterDescriptor(
            description=description)).value
    except Exception as exc:   # rclpy raises several types for a wrongly typed override
        raise NodeExit(2, f"parameter {name}: {exc}") from exc


def declare_config(node: Node, config_cls, base: dict[str, Any]) -> dict[str, Any]:
    """Declare one parameter per field of a config dataclass, defaulting to `base` (a preset
    file's values) or the field default; returns the values (validated by the caller)."""
    values = {}
    for f in dataclasses.fields(config_cls):
        default = base.get(f.name, f.default if f.default is not dataclasses.MISSING
                           else f.default_factory())
        if isinstance(f.default, float) and isinstance(default, int) and \
                not isinstance(default, bool):
            default = float(default)
        values[f.name] = declare(node, f.name, default, f.metadata["description"])
    return values


def run(make_node: Callable[[], Node], name: str) -> None:
    """rclpy.init, build the node, spin until done or SIGINT/SIGTERM, clean shutdown; exit
    with the node's NodeExit code (2 for bad input, with the reason logged)."""
    rclpy.init(args=sys.argv)
    # SIGTERM (from a launcher or systemd) ends the node as cleanly as Ctrl-C does.
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    executor = SingleThreadedExecutor()
    node = None
    code = 0
    try:
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except NodeExit as exc:
        code = exc.code
        if str(exc):
            log = node.get_logger() if node is not None else rclpy.logging.get_logger(name)
            (log.info if code == 0 else log.error)(str(exc))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # rclpy's signal handler may shut the context down while spin builds its wait set
        # (a known race): after a shutdown that is a clean exit.
        if rclpy.ok():
            raise
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)
