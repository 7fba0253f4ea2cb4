"""The simulator node: evaluates the EvaluationRequests addressed to it with the batched
Walker2d evaluator and publishes EvaluationResults; heartbeats on eneat/worker_status.

Each episode setting has one evaluation that runs for the node's life on its own thread
(`BatchEvaluator.serve`): a request's genomes are put into it as they arrive and share the
slots with whatever is running, and each request is answered the moment its last genome is
done, so that the evolver can hand out the next small request while the slots stay busy.
A malformed genome (or episode setting) yields an error result for that genome (or
request); the node stays up.
"""
from __future__ import annotations

import os
import socket
import threading
import time

from eneat_interfaces.msg import EvaluationRequest, EvaluationResult, WorkerStatus
from rclpy.node import Node

from .. import messages
from ..neat.config import ConfigError
from ..neat.evaluation import Evaluation
from ..neat.genome import GenomeError
from ..sim.batch import BatchEvaluator, Feed
from ..sim.config import EpisodeConfig
from .common import (HEARTBEAT_QOS, REQUESTS, RESULTS, WORK_QOS, WORKER_STATUS, declare, run)


class Simulator(Node):
    def __init__(self) -> None:
        super().__init__("simulator")
        self.slots = max(1, declare(self, "slots", 64, "simulations stepped at once"))
        self.threads = declare(self, "threads", 0, "physics threads (0: all cores)")
        self.sim_id = declare(self, "simulator_id", f"{socket.gethostname()}-{os.getpid()}",
                              "unique name of this simulator (default: host-pid)")
        period = declare(self, "heartbeat_period_s", 0.5, "seconds between heartbeats")
        self.results = self.create_publisher(EvaluationResult, RESULTS, WORK_QOS)
        self.status = self.create_publisher(WorkerStatus, WORKER_STATUS, HEARTBEAT_QOS)
        self.create_subscription(EvaluationRequest, REQUESTS, self.on_request, WORK_QOS)
        self.create_timer(period, self.heartbeat)
        self.busy_slots = 0                     # genomes put and not yet answered
        self.evaluated = 0
        self.steps_per_second = 0.0
        self._steps, self._rate_since = 0, (0, time.monotonic())
        self._lock = threading.Lock()
        self._feeds: dict[EpisodeConfig, tuple[BatchEvaluator, Feed, threading.Thread]] = {}
        self.get_logger().info(f"simulator {self.sim_id}: {self.slots} slots, ready")
        self.heartbeat()

    def on_request(self, msg: EvaluationRequest) -> None:
        if msg.simulator_id in ("", self.sim_id):
            self._submit(msg)

    def heartbeat(self) -> None:
        with self._lock:
            steps, (since_steps, since) = self._steps, self._rate_since
            now = time.monotonic()
            if now - since >= 1.0:
                self.steps_per_second = (steps - since_steps) / (now - since)
                self._rate_since = (steps, now)
            busy = self.busy_slots
        msg = WorkerStatus(simulator_id=self.sim_id, slots=self.slots,
                           free_slots=max(0, self.slots - busy),
                           evaluated=self.evaluated, steps_per_second=self.steps_per_second,
                           threads=self.threads or (os.cpu_count() or 1))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status.publish(msg)

    def destroy_node(self) -> None:
        for evaluator, feed, thread in self._feeds.values():
            feed.close()
            thread.join(timeout=5.0)
            evaluator.close()
        super().destroy_node()

    # ----------------------------------------------------------------------- requests
    def _submit(self, req: EvaluationRequest) -> None:
        """Check a request and put its genomes into the evaluation for its episode; the
        answer is published when the last of them is done (at once if none can run)."""
        answers: list[Evaluation | None] = [None] * len(req.genomes)
        episode = self._episode(req)
        problem = episode if isinstance(episode, str) else None
        if problem is None and len(req.episode_seeds) != len(req.genomes):
            problem = "request: episode_seeds and genomes differ in length"
        jobs, where = [], []
        for g, genome_msg in enumerate(req.genomes):
            if problem is not None:
                answers[g] = Evaluation(genome_msg.key, float("-inf"), error=problem)
                continue
            try:
                genome = messages.genome_from_msg(genome_msg, f"genome {genome_msg.key}")
            except GenomeError as exc:
                answers[g] = Evaluation(genome_msg.key, float("-inf"), error=str(exc))
                continue
            jobs.append((genome, int(req.episode_seeds[g])))
            where.append(g)
        if not jobs:
            self._answer(req, answers)
            return

        def on_done(results: list[Evaluation]) -> None:   # on an evaluation thread
            for g, result in zip(where, results):
                answers[g] = result
            with self._lock:
                self.busy_slots -= len(jobs)
                self._steps += sum(int(e.metrics.get("steps", 0)) for e in results)
            self._answer(req, answers)

        with self._lock:
            self.busy_slots += len(jobs)
        self._feed(episode).put(jobs, on_done)

    def _answer(self, req: EvaluationRequest, evaluations: list[Evaluation]) -> None:
        with self._lock:
            self.evaluated += len(evaluations)
        self.results.publish(messages.result_to_msg(
            req.run_id, req.request_id, self.sim_id, evaluations,
            self.get_clock().now().to_msg()))

    def _feed(self, episode: EpisodeConfig) -> Feed:
        """The running evaluation for `episode`, started on first use."""
        if episode not in self._feeds:
            evaluator = BatchEvaluator(episode, slots=self.slots, threads=self.threads)
            feed = Feed()
            thread = threading.Thread(target=self._serve, args=(evaluator, feed),
                                      name="evaluate", daemon=True)
            self._feeds[episode] = (evaluator, feed, thread)
            thread.start()
        return self._feeds[episode][1]

    def _serve(self, evaluator: BatchEvaluator, feed: Feed) -> None:
        try:
            evaluator.serve(feed)
        except Exception as exc:       # the node stays up; its requests time out elsewhere
            self.get_logger().error(f"evaluation stopped: {exc!r}")

    def _episode(self, req: EvaluationRequest) -> EpisodeConfig | str:
        try:
            return EpisodeConfig.from_mapping(messages.episode_from_msg(req.episode),
                                              "request episode")
        except (ConfigError, ValueError) as exc:
            return str(exc)


def main() -> None:
    run(Simulator, "simulator")


if __name__ == "__main__":
    main()
