"""Helpers for tests that talk ROS 2 over real DDS, in this process and in child processes.

Isolation: conftest.py calls `isolate_ros_environment()` once per pytest session, before any test
runs. It gives the session a ROS_DOMAIN_ID of its own (1..101, held with a lock file so that two
pytest sessions on one machine never share one) and LOCALHOST discovery, in `os.environ`: rclpy in
this process and every child started from it inherit both, so nothing outside the session sees
its traffic and it sees nothing else.

Waiting: DDS discovery on one machine takes 0 to a few seconds. Never sleep and hope: wait for the
graph (`RosSession.wait_for_subscribers` / `wait_for_publishers`) or for a child's output line
(`Child.wait_for_line`), each with a deadline that fails the test with everything the children
printed.

Cleanup: start children through the `children` fixture (a `ChildProcesses`); it stops every one
(SIGINT, then SIGTERM, then SIGKILL, to the child's whole process group) when the test ends,
passed or failed, and prints their output, which pytest shows for a failed test.

Typical use:

    def test_something(ros, children):
        peer = children.python(str(HERE / "my_peer.py"), "--mode", "echo")
        peer.wait_for_line("READY")
        pub = ros.node.create_publisher(Msg, "topic", 10)
        ros.wait_for_subscribers(pub)
        ...
        got = ros.spin_until(lambda: received, what="the reply")
"""
from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Sequence

from eneat_ros.launcher import reserve_domain_id

ROOT = Path(__file__).resolve().parents[1]
TEST_DIR = Path(__file__).resolve().parent


DEFAULT_TIMEOUT = 20.0  # seconds; generous for a loaded 2-core CI machine



# --------------------------------------------------------------------------------- environment
def isolate_ros_environment(domain_id: int | None = None) -> int:
    """Put this process (and so every child started later) on a domain of its own with
    LOCALHOST-only discovery. Call before the first rclpy.init. Returns the domain id.
    ENEAT_TEST_ROS_DOMAIN_ID in the environment chooses the id by hand."""
    if domain_id is None:
        forced = os.environ.get("ENEAT_TEST_ROS_DOMAIN_ID")
        domain_id = int(forced) if forced else reserve_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # Anything that would reach past this machine or this domain: a discovery server, static
    # peers, the deprecated ROS_LOCALHOST_ONLY (which conflicts with the range above).
    for name in ("ROS_DISCOVERY_SERVER", "ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY"):
        os.environ.pop(name, None)
    # rclpy.init fails with 'Failed to get logging directory' when HOME is unset.
    if not os.environ.get("HOME") and not os.environ.get("ROS_LOG_DIR"):
        os.environ["ROS_LOG_DIR"] = str(ROOT / "log" / "ros-test")
    return domain_id


def ros_env(**overrides: str) -> dict[str, str]:
    """The environment for a ROS child process: this process's (domain, discovery range,
    LD_LIBRARY_PATH, the ROS wheels' bootstrap guard: always pass them on together), unbuffered
    Python output, plus `overrides`."""
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    env.update(overrides)
    return env


# ------------------------------------------------------------------------------------- children
class Child:
    """A child process whose stdout and stderr (merged) a thread collects line by line."""

    def __init__(self, argv: Sequence[str], *, env: dict[str, str] | None = None,
                 cwd: str | os.PathLike | None = None, name: str | None = None):
        self.argv = list(argv)
        self.name = name or Path(self.argv[0]).name
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self.proc = subprocess.Popen(
            self.argv, env=env if env is not None else ros_env(), cwd=cwd or ROOT,
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1,
            start_new_session=True)  # its own process group: stop() reaches its children too
        self._reader = threading.Thread(target=self._read, name=f"reader-{self.name}",
                                        daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._cond:
                self.lines.append(line.rstrip("\n"))
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    @property
    def pid(self) -> int:
        return self.proc.pid

    def output(self) -> str:
        with self._cond:
            return "\n".join(self.lines)

    def wait_for_line(self, pattern: str, timeout: float = DEFAULT_TIMEOUT) -> re.Match:
        """Wait until an output line matches the regular expression `pattern` (searched, so
        a plain word works) and return the match. Fails at the deadline or when the child
        exits first, with the child's output."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        seen = 0
        with self._cond:
            while True:
                for line in self.lines[seen:]:
                    match = regex.search(line)
                    if match:
                        return match
                seen = len(self.lines)
                exited = self.proc.poll() is not None and not self._reader.is_alive()
                left = deadline - time.monotonic()
                if exited or left <= 0:
                    why = (f"exited with {self.proc.returncode}" if exited
                           else f"timed out after {timeout:.1f} s")
                    raise AssertionError(
                        f"{self.name}: no line matching {pattern!r} ({why}). Output:\n"
                        f"{chr(10).join(self.lines)}")
                self._cond.wait(timeout=min(left, 0.2))

    def stop(self, timeout: float = 5.0) -> int | None:
        """Stop the child's process group: SIGINT (a ROS node's clean shutdown), then SIGTERM,
        then SIGKILL, each after `timeout` seconds. Returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                continue
        else:
            self.proc.wait()
        self._reader.join(timeout=2.0)
        return self.proc.returncode


class ChildProcesses:
    """The children of one test. `stop_all()` (the fixture calls it) ends every one."""

    def __init__(self) -> None:
        self.children: list[Child] = []

    def spawn(self, argv: Sequence[str], **kwargs) -> Child:
        child = Child(argv, **kwargs)
        self.children.append(child)
        return child

    def python(self, *args: str, **kwargs) -> Child:
        """Run `sys.executable *args` (this venv's python) as a child."""
        kwargs.setdefault("name", Path(args[0]).name if args else "python")
        return self.spawn([sys.executable, *args], **kwargs)

    def stop_all(self) -> None:
        for child in reversed(self.children):
            child.stop()

    def report(self) -> str:
        return "\n".join(
            f"----- {c.name} (pid {c.pid}, exit {c.proc.returncode}) {' '.join(c.argv)}\n"
            f"{c.output()}" for c in self.children)


# ----------------------------------------------------------------------------- ROS in-process
class RosSession:
    """rclpy in this process with a context of its own (so tests do not share global rclpy
    state), one node and an executor to spin it."""

    def __init__(self, node_name: str = "test_node"):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(node_name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Callable[[], object], timeout: float = DEFAULT_TIMEOUT,
                   what: str = "the condition"):
        """Spin until `predicate()` is truthy and return its value; fail at the deadline."""
        deadline = time.monotonic() + timeout
        while True:
            value = predicate()
            if value:
                return value
            if time.monotonic() >= deadline:
                raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for_subscribers(self, publisher, count: int = 1,
                             timeout: float = DEFAULT_TIMEOUT) -> None:
        """Wait until `publisher` has matched `count` subscriptions."""
        self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout,
                        f"{count} subscriber(s) on {publisher.topic_name}")

    def wait_for_publishers(self, subscription, count: int = 1,
                            timeout: float = DEFAULT_TIMEOUT) -> None:
        """Wait until `subscription` has matched `count` publishers."""
        self.spin_until(lambda: subscription.get_publisher_count() >= count, timeout,
                        f"{count} publisher(s) on {subscription.topic_name}")

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


# ----------------------------------------------------------------------------------- messages
NAN = "NaN"  # what a NaN float becomes in to_plain(), so that NaN compares equal to NaN


def to_plain(value):
    """A ROS message as plain Python data (dicts, lists, numbers, strings), recursively, with
    NaN replaced by the string "NaN": `to_plain(received) == to_plain(sent)` compares every
    field. (rosidl_runtime_py's message_to_ordereddict is not in the PyPI wheels.)"""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if isinstance(value, float):
        return NAN if math.isnan(value) else value
    if isinstance(value, (list, tuple)) or type(value).__name__ in ("array", "ndarray"):
        return [to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value
