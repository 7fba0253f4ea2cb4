"""The evolver node: Evolution (ask/tell) with its results arriving over DDS.

It hands batches of genomes to simulators by their advertised slots (`Dispatcher`), tells
evolution each accepted result, and after every generation checkpoints the run directory and
publishes the population statistics (latched) and, when it improved, the champion (latched).
It exits with status 0 when the run's stopping condition is met, leaving champion.json.
"""
from __future__ import annotations

import time
import uuid

from eneat_interfaces.msg import EvaluationRequest, EvaluationResult, Genome as GenomeMsg
from eneat_interfaces.msg import PopulationStats, WorkerStatus
from rclpy.node import Node

from .. import messages
from ..dispatch import Dispatcher
from ..neat.checkpoint import CheckpointError
from ..neat.config import ConfigError, NeatConfig, read_parameter_file
from ..run_config import RunConfig
from ..run_dir import RunDirectory
from ..sim.config import EpisodeConfig
from ..sim.seeds import episode_seed
from .common import (CHAMPION, HEARTBEAT_QOS, LATCHED_QOS, POPULATION_STATS, REQUESTS, RESULTS,
                     WORK_QOS, WORKER_STATUS, NodeExit, declare, declare_config, run)


class Evolver(Node):
    def __init__(self) -> None:
        super().__init__("evolver")
        config_file = declare(self, "config_file", "", "preset YAML whose values are the "
                              "defaults of every other parameter")
        try:
            base = read_parameter_file(config_file) if config_file else {}
        except ConfigError as exc:
            raise NodeExit(2, str(exc)) from exc
        values = {**declare_config(self, NeatConfig, base),
                  **declare_config(self, EpisodeConfig, base),
                  "seed": declare(self, "seed", int(base.get("seed", 0)), "run seed")}
        run_dir = declare(self, "run_dir", "runs/evolver", "run directory: config, stats, "
                          "checkpoints, champion.json")
        resume = declare(self, "resume", False, "continue the run in run_dir after a crash")
        self.run_id = declare(self, "run_id", "", "id echoed by results (empty: a new one "
                              "for every start)") or uuid.uuid4().hex[:12]
        period = declare(self, "dispatch_period_s", 0.05, "how often work is handed out")
        heartbeat_timeout = declare(self, "heartbeat_timeout_s", 5.0, "a simulator silent "
                                    "this long is dropped and its work re-assigned")
        self.request_timeout = declare(self, "request_timeout_s", 600.0, "a request older than "
                                       "this is re-issued to another simulator")
        # DDS discovery can take seconds per simulator: without waiting, the first
        # generations of a run started with N simulators would run on fewer of them.
        self.min_simulators = declare(self, "min_simulators", 1, "simulators to wait for "
                                      "before the first work is handed out")
        self.min_simulators_timeout = declare(self, "min_simulators_timeout_s", 30.0,
                                              "start with fewer after waiting this long")
        self._waiting_since: float | None = time.monotonic()
        try:
            self.config = RunConfig.from_mapping(values, "evolver parameters")
            self.run_dir = RunDirectory(run_dir)
            self.evo = self.run_dir.open(self.config, resume)
        except (ConfigError, CheckpointError) as exc:
            raise NodeExit(2, str(exc)) from exc
        self.episode_msg = messages.episode_to_msg(self.config.episode.to_mapping())
        queue_factor = declare(self, "queue_factor", 1.25, "genomes kept outstanding per "
                               "simulator, in multiples of its slots")
        request_share = declare(self, "request_share", 0.25, "largest request, as a "
                                "fraction of the simulator's slots")
        if not (queue_factor > 0 and 0 < request_share <= queue_factor):
            raise NodeExit(2, f"queue_factor = {queue_factor} and request_share = "
                              f"{request_share}: need 0 < request_share <= queue_factor")
        self.dispatcher = Dispatcher(heartbeat_timeout, self.request_timeout, queue_factor,
                                     request_share)
        self.genome_msgs: dict[int, GenomeMsg] = {}
        self._msgs_generation = -1
        self.linger = declare(self, "exit_linger_s", 1.0, "seconds the finished evolver keeps "
                              "its latched topics up before exiting")
        self.ignored = 0
        self._finishing = False

        self.requests = self.create_publisher(EvaluationRequest, REQUESTS, WORK_QOS)
        self.stats_pub = self.create_publisher(PopulationStats, POPULATION_STATS, LATCHED_QOS)
        self.champion_pub = self.create_publisher(GenomeMsg, CHAMPION, LATCHED_QOS)
        self.create_subscription(EvaluationResult, RESULTS, self.on_result, WORK_QOS)
        self.create_subscription(WorkerStatus, WORKER_STATUS, self.on_status, HEARTBEAT_QOS)
        self.create_timer(period, self.dispatch)
        if self.evo.champion is not None:
            self.champion_pub.publish(messages.genome_to_msg(self.evo.champion))
        self.get_logger().info(
            f"run {self.run_id}: {self.config.neat.strategy}, population "
            f"{self.config.neat.population_size}, {len(self.evo.history)} generations done, "
            f"run directory {self.run_dir.path}; waiting for simulators")
        self._check_done()

    # ----------------------------------------------------------------------- callbacks
    def on_status(self, msg: WorkerStatus) -> None:
        if self.dispatcher.heartbeat(msg.simulator_id, msg.slots, time.monotonic()):
            self.get_logger().info(f"simulator {msg.simulator_id} joined ({msg.slots} slots)")
            self.dispatch()

    def dispatch(self) -> None:
        now = time.monotonic()
        for gone in self.dispatcher.drop_silent(now):
            self.get_logger().warning(f"simulator {gone} went silent; its work is re-assigned")
        if self._waiting_since is not None:
            if (len(self.dispatcher.workers) < self.min_simulators and
                    now - self._waiting_since < self.min_simulators_timeout):
                return
            self._waiting_since = None
        pending = [g.key for g in self.evo.ask()]
        for a in self.dispatcher.assign(pending, now):
            msg = EvaluationRequest(run_id=self.run_id, generation=self.evo.generation,
                                    request_id=a.request_id, simulator_id=a.worker_id,
                                    episode=self.episode_msg, deadline_s=self.request_timeout)
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.genomes = [self._genome_msg(k) for k in a.keys]
            msg.episode_seeds = [episode_seed(self.config.seed, k) for k in a.keys]
            self.requests.publish(msg)

    def on_result(self, msg: EvaluationResult) -> None:
        if msg.run_id != self.run_id:
            self.ignored += len(msg.evaluations)
            return
        keys = set(self.dispatcher.accept(msg.request_id,
                                          [e.genome_key for e in msg.evaluations]))
        fresh = [messages.evaluation_from_msg(e) for e in msg.evaluations
                 if e.genome_key in keys and self.evo.is_pending(e.genome_key)]
        self.ignored += len(msg.evaluations) - len(fresh)
        completed = self.evo.tell(fresh)
        if fresh:
            # The next generation's first requests go out before the checkpoint is written,
            # so that the simulators work while the evolver records.
            self.dispatch()
        for stats in completed:
            self._record(stats)

    # ----------------------------------------------------------------------- internals
    def _genome_msg(self, key: int) -> GenomeMsg:
        """Messages of the current generation's genomes, converted once a generation (a
        re-assigned genome is sent again)."""
        if self._msgs_generation != self.evo.generation:
            self.genome_msgs = {g.key: messages.genome_to_msg(g) for g in self.evo.ask()}
            self._msgs_generation = self.evo.generation
        return self.genome_msgs[key]

    def _record(self, stats) -> None:
        line = self.run_dir.record(self.evo, stats, self.config, self.run_id)
        self.stats_pub.publish(messages.stats_to_msg(
            stats, self.run_id, self.config.neat.strategy, line["evaluations_per_second"],
            line["elapsed_s"], self.ignored + self.dispatcher.ignored + self.evo.ignored_results,
            self.get_clock().now().to_msg()))
        if stats.champion_improved:
            self.champion_pub.publish(messages.genome_to_msg(self.evo.champion))
        self.get_logger().info(
            f"generation {stats.generation}: best {stats.best_fitness:.4g} mean "
            f"{stats.mean_fitness:.4g} diversity {stats.diversity:.4g} species "
            f"{stats.species_count} evaluations {stats.evaluations}")
        self._check_done()

    def _check_done(self) -> None:
        if self.evo.done and not self._finishing:
            self._finishing = True
            self.get_logger().info(f"run complete after {len(self.evo.history)} generations; "
                                   f"champion: {self.run_dir.champion_path}")
            # Linger so that subscribers receive the last latched stats and champion.
            self.create_timer(self.linger, self._exit)

    def _exit(self) -> None:
        raise NodeExit(0)


def main() -> None:
    run(Evolver, "evolver")


if __name__ == "__main__":
    main()
