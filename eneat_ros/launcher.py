"""`eneat launch`: the ROS graph of a training run (evolver + N simulators) on any machine
with this package, without the ros2 command line.

The processes get a ROS domain of their own and LOCALHOST discovery, so two launches on one
machine never see each other. Progress comes from the latched eneat/population_stats, as any
ROS monitor would see it. At the end, or on Ctrl-C, every process is stopped (SIGINT, then
SIGTERM, then SIGKILL).
"""
from __future__ import annotations

import fcntl
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

DOMAIN_IDS = range(1, 102)       # safe with Fast DDS's default port mapping; 0 is everyone's
_held_locks: list = []


def reserve_domain_id() -> int:
    """A ROS_DOMAIN_ID in 1..101 that no other process using this function holds, kept until
    this process exits."""
    start = os.getpid() + random.randrange(len(DOMAIN_IDS))
    for i in range(len(DOMAIN_IDS)):
        domain_id = DOMAIN_IDS[(start + i) % len(DOMAIN_IDS)]
        path = Path(tempfile.gettempdir()) / f"eneat_ros-domain-{domain_id}.lock"
        try:
            handle = open(path, "a")
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue
        _held_locks.append(handle)
        return domain_id
    raise RuntimeError("all ROS domain ids 1..101 are in use on this machine")


def node_command(node: str, params: dict[str, object]) -> list[str]:
    argv = [sys.executable, "-m", f"eneat_ros.nodes.{node}", "--ros-args"]
    for name, value in params.items():
        argv += ["-p", f"{name}:={_ros_value(value)}"]
    return argv


def _ros_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def stop(procs: list[subprocess.Popen], timeout: float = 10.0) -> None:
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            return
        for p in alive:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and any(p.poll() is None for p in alive):
            time.sleep(0.05)


def launch(evolver_params: dict[str, object], simulators: int, slots: int = 64,
           threads: int = 0, on_stats: Callable[[object], None] | None = None,
           log_dir: Path | None = None) -> int:
    """Run evolver + simulators to completion; returns the evolver's exit status."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(reserve_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    for name in ("ROS_DISCOVERY_SERVER", "ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY"):
        env.pop(name, None)
    log_dir = log_dir or Path(str(evolver_params["run_dir"])) / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    threads = threads or max(1, (os.cpu_count() or 1) // simulators)
    procs: list[subprocess.Popen] = []

    def spawn(name: str, argv: list[str]) -> subprocess.Popen:
        out = open(log_dir / f"{name}.log", "w")
        p = subprocess.Popen(argv, env=env, stdout=out, stderr=subprocess.STDOUT,
                             stdin=subprocess.DEVNULL, start_new_session=True)
        procs.append(p)
        return p

    monitor = _StatsMonitor(env, on_stats) if on_stats else None
    try:
        evolver = spawn("evolver", node_command("evolver", {"min_simulators": simulators,
                                                            **evolver_params}))
        for i in range(simulators):
            spawn(f"simulator-{i}", node_command("simulator", {
                "slots": slots, "threads": threads, "simulator_id": f"sim-{i}"}))
        while evolver.poll() is None:
            if monitor:
                monitor.spin(0.2)
            else:
                time.sleep(0.2)
        if monitor:
            monitor.spin(0.5)            # the last latched stats
        return evolver.returncode
    finally:
        stop(procs)
        if monitor:
            monitor.close()


class _StatsMonitor:
    """An in-process rclpy node on the launch's domain, following eneat/population_stats."""

    def __init__(self, env: dict[str, str], on_stats: Callable[[object], None]):
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        import rclpy
        from eneat_interfaces.msg import PopulationStats
        from rclpy.executors import SingleThreadedExecutor

        from .nodes.common import LATCHED_QOS, POPULATION_STATS
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("eneat_launch_monitor", context=self.context)
        self.node.create_subscription(PopulationStats, POPULATION_STATS, on_stats, LATCHED_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=max(0.0, deadline - time.monotonic()))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)
