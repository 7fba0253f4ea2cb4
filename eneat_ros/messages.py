"""Conversions between eneat_ros data and eneat_interfaces messages: the only module that
knows both.

Incoming messages are untrusted: `genome_from_msg` validates through `Genome.from_dict`, so a
malformed genome raises GenomeError naming the field, never a half-built object.
"""
from __future__ import annotations

import math

from eneat_interfaces.msg import (EpisodeSettings, EvaluationResult, Genome as GenomeMsg,
                                  GenomeEvaluation, PopulationStats)

from .neat.evaluation import Evaluation
from .neat.evolution import GenerationStats
from .neat.genome import Genome


def genome_to_msg(genome: Genome) -> GenomeMsg:
    d = genome.to_dict()
    n, c = d["nodes"], d["connections"]
    return GenomeMsg(
        key=genome.key, num_inputs=genome.num_inputs, num_outputs=genome.num_outputs,
        node_ids=n["id"], node_bias=n["bias"], node_response=n["response"],
        node_activation=n["activation"], node_aggregation=n["aggregation"],
        conn_innovation=c["innovation"], conn_in=c["in"], conn_out=c["out"],
        conn_weight=c["weight"], conn_enabled=c["enabled"],
        fitness=math.nan if genome.fitness is None else float(genome.fitness))


def genome_from_msg(msg: GenomeMsg, where: str = "genome") -> Genome:
    # Array fields are array.array (numbers: the generated setters convert whatever they are
    # given) or lists (bool, string): make plain lists of Python scalars so validation sees
    # exactly what the format allows.
    genome = Genome.from_dict({
        "key": int(msg.key), "num_inputs": int(msg.num_inputs),
        "num_outputs": int(msg.num_outputs),
        "nodes": {"id": msg.node_ids.tolist(), "bias": msg.node_bias.tolist(),
                  "response": msg.node_response.tolist(),
                  "activation": list(msg.node_activation),
                  "aggregation": list(msg.node_aggregation)},
        "connections": {"innovation": msg.conn_innovation.tolist(),
                        "in": msg.conn_in.tolist(), "out": msg.conn_out.tolist(),
                        "weight": msg.conn_weight.tolist(),
                        "enabled": [bool(v) for v in msg.conn_enabled]},
    }, where)
    genome.fitness = None if math.isnan(msg.fitness) else float(msg.fitness)
    return genome


def episode_to_msg(settings: dict) -> EpisodeSettings:
    """From an EpisodeConfig mapping: the fixed fields, plus every other key as a reward
    parameter (name/value pairs), so new reward keys need no message change."""
    fixed = {"env_id", "max_steps", "frame_skip", "terminate_when_unhealthy",
             "reset_noise_scale", "reward"}
    extra = sorted(k for k in settings if k not in fixed)
    return EpisodeSettings(
        env_id=settings["env_id"], max_steps=settings["max_steps"],
        frame_skip=settings["frame_skip"],
        terminate_when_unhealthy=settings["terminate_when_unhealthy"],
        reset_noise_scale=float(settings["reset_noise_scale"]), reward=settings["reward"],
        reward_param_names=extra, reward_param_values=[float(settings[k]) for k in extra])


def episode_from_msg(msg: EpisodeSettings) -> dict:
    """A mapping for EpisodeConfig.from_mapping (which validates it)."""
    if len(msg.reward_param_names) != len(msg.reward_param_values):
        raise ValueError("episode settings: reward_param_names and reward_param_values differ "
                         "in length")
    out = {"env_id": msg.env_id, "max_steps": int(msg.max_steps),
           "frame_skip": int(msg.frame_skip),
           "terminate_when_unhealthy": bool(msg.terminate_when_unhealthy),
           "reset_noise_scale": float(msg.reset_noise_scale), "reward": msg.reward}
    out.update(zip(msg.reward_param_names, (float(v) for v in msg.reward_param_values)))
    return out


def evaluation_to_msg(e: Evaluation) -> GenomeEvaluation:
    m = e.metrics
    return GenomeEvaluation(
        genome_key=e.key, fitness=float(e.fitness),
        gym_return=float(m.get("gym_return", math.nan)),
        distance=float(m.get("distance", math.nan)), steps=int(m.get("steps", 0)),
        behaviour=[float(b) for b in e.behaviour], error=e.error)


def evaluation_from_msg(msg: GenomeEvaluation) -> Evaluation:
    return Evaluation(int(msg.genome_key), float(msg.fitness),
                      tuple(float(b) for b in msg.behaviour),
                      {"gym_return": float(msg.gym_return), "distance": float(msg.distance),
                       "steps": int(msg.steps)}, msg.error)


def result_to_msg(run_id: str, request_id: int, simulator_id: str,
                  evaluations: list[Evaluation], stamp) -> EvaluationResult:
    msg = EvaluationResult(run_id=run_id, request_id=request_id, simulator_id=simulator_id,
                           evaluations=[evaluation_to_msg(e) for e in evaluations])
    msg.header.stamp = stamp
    return msg


def stats_to_msg(stats: GenerationStats, run_id: str, strategy: str,
                 evaluations_per_second: float, elapsed_s: float, ignored_results: int,
                 stamp) -> PopulationStats:
    msg = PopulationStats(
        run_id=run_id, strategy=strategy, generation=stats.generation,
        evaluations=stats.evaluations, best_fitness=stats.best_fitness,
        mean_fitness=stats.mean_fitness, std_fitness=stats.std_fitness,
        diversity=stats.diversity, species_count=stats.species_count,
        species_ids=[s.key for s in stats.species], species_sizes=[s.size for s in stats.species],
        species_best=[s.best_fitness for s in stats.species], champion_key=stats.champion_key,
        champion_fitness=stats.champion_fitness, evaluations_per_second=evaluations_per_second,
        elapsed_s=elapsed_s, ignored_results=ignored_results)
    msg.header.stamp = stamp
    return msg
