"""The simulator node: evaluates the EvaluationRequests addressed to it with the batched
Walker2d evaluator and publishes EvaluationResults; heartbeats on eneat/worker_status.

Evaluation runs on a worker thread so heartbeats keep flowing during a long batch; requests
waiting in the queue are evaluated together, which keeps all slots busy. A malformed genome
(or episode setting) yields an error result for that genome (or request); the node stays up.
"""
from __future__ import annotations

import os
import queue
import socket
import threading
import time

from eneat_interfaces.msg import EvaluationRequest, EvaluationResult, WorkerStatus
from rclpy.node import Node

from .. import messages
from ..neat.config import ConfigError
from ..neat.evaluation import Evaluation
from ..neat.genome import GenomeError
from ..sim.batch import BatchEvaluator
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
        self.queue: queue.Queue[EvaluationRequest | None] = queue.Queue()
        self.busy_slots = 0
        self.evaluated = 0
        self.steps_per_second = 0.0
        self._evaluators: dict[EpisodeConfig, BatchEvaluator] = {}
        self._worker = threading.Thread(target=self._work, name="evaluate", daemon=True)
        self._worker.start()
        self.get_logger().info(f"simulator {self.sim_id}: {self.slots} slots, ready")
        self.heartbeat()

    def on_request(self, msg: EvaluationRequest) -> None:
        if msg.simulator_id in ("", self.sim_id):
            self.queue.put(msg)

    def heartbeat(self) -> None:
        msg = WorkerStatus(simulator_id=self.sim_id, slots=self.slots,
                           free_slots=max(0, self.slots - self.busy_slots),
                           evaluated=self.evaluated, steps_per_second=self.steps_per_second,
                           threads=self.threads or (os.cpu_count() or 1))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status.publish(msg)

    def destroy_node(self) -> None:
        self.queue.put(None)
        self._worker.join(timeout=5.0)
        for evaluator in self._evaluators.values():
            evaluator.close()
        super().destroy_node()

    # ----------------------------------------------------------------------- worker thread
    def _work(self) -> None:
        while True:
            batch = [self.queue.get()]
            while not self.queue.empty():
                batch.append(self.queue.get_nowait())
            if None in batch:
                return
            # Requests are grouped by episode settings: one evaluator call per group.
            groups: dict[EpisodeConfig | str, list[EvaluationRequest]] = {}
            for req in batch:
                groups.setdefault(self._episode(req), []).append(req)
            for episode, reqs in groups.items():
                self._evaluate(episode, reqs)

    def _episode(self, req: EvaluationRequest) -> EpisodeConfig | str:
        try:
            return EpisodeConfig.from_mapping(messages.episode_from_msg(req.episode),
                                              "request episode")
        except (ConfigError, ValueError) as exc:
            return str(exc)

    def _evaluate(self, episode: EpisodeConfig | str, reqs: list[EvaluationRequest]) -> None:
        answers: list[list[Evaluation | None]] = []
        jobs, where = [], []
        for r, req in enumerate(reqs):
            answers.append([None] * len(req.genomes))
            problem = episode if isinstance(episode, str) else None
            if problem is None and len(req.episode_seeds) != len(req.genomes):
                problem = "request: episode_seeds and genomes differ in length"
            for g, genome_msg in enumerate(req.genomes):
                if problem is not None:
                    answers[r][g] = Evaluation(genome_msg.key, float("-inf"), error=problem)
                    continue
                try:
                    genome = messages.genome_from_msg(genome_msg, f"genome {genome_msg.key}")
                except GenomeError as exc:
                    answers[r][g] = Evaluation(genome_msg.key, float("-inf"), error=str(exc))
                    continue
                jobs.append((genome, int(req.episode_seeds[g])))
                where.append((r, g))
        if jobs:
            evaluator = self._evaluators.get(episode)
            if evaluator is None:
                evaluator = self._evaluators[episode] = BatchEvaluator(
                    episode, slots=self.slots, threads=self.threads)
            self.busy_slots = min(self.slots, len(jobs))
            start = time.monotonic()
            results = evaluator.evaluate(jobs)
            elapsed = time.monotonic() - start
            self.busy_slots = 0
            steps = sum(int(e.metrics.get("steps", 0)) for e in results)
            self.steps_per_second = steps / max(elapsed, 1e-9)
            for (r, g), result in zip(where, results):
                answers[r][g] = result
        for req, evaluations in zip(reqs, answers):
            self.evaluated += len(evaluations)
            self.results.publish(messages.result_to_msg(
                req.run_id, req.request_id, self.sim_id, evaluations,
                self.get_clock().now().to_msg()))


def main() -> None:
    run(Simulator, "simulator")


if __name__ == "__main__":
    main()
