"""neat-python 2.x run the way its users run it: the baseline of the benchmarks.

The evaluation function is the one a neat-python user writes for Walker2d (one environment
per worker process, kept between genomes; the observation passed to `activate` as it comes),
given the same genomes and episode seeds as the batched evaluator so that both do the same
episodes.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import gymnasium
import neat

from eneat_ros.neat.genome import Genome
from eneat_ros.sim.config import EpisodeConfig
from eneat_ros.sim.seeds import episode_seed

CONFIG = """
[NEAT]
fitness_criterion     = max
fitness_threshold     = 1e9
pop_size              = 64
reset_on_extinction   = False
no_fitness_termination = False

[DefaultGenome]
num_inputs            = 17
num_outputs           = 6
num_hidden            = 0
feed_forward          = True
initial_connection    = partial_direct 0.5
activation_default    = clamped
activation_options    = clamped
activation_mutate_rate = 0.0
aggregation_default   = sum
aggregation_options   = sum
aggregation_mutate_rate = 0.0
bias_init_mean        = 0.0
bias_init_stdev       = 1.0
bias_max_value        = 30.0
bias_min_value        = -30.0
bias_mutate_power     = 0.5
bias_mutate_rate      = 0.7
bias_replace_rate     = 0.1
response_init_mean    = 1.0
response_init_stdev   = 0.0
response_max_value    = 30.0
response_min_value    = -30.0
response_mutate_power = 0.0
response_mutate_rate  = 0.0
response_replace_rate = 0.0
weight_init_mean      = 0.0
weight_init_stdev     = 1.0
weight_max_value      = 30
weight_min_value      = -30
weight_mutate_power   = 0.5
weight_mutate_rate    = 0.8
weight_replace_rate   = 0.1
enabled_default       = True
enabled_mutate_rate   = 0.01
compatibility_disjoint_coefficient = 1.0
compatibility_weight_coefficient   = 0.5
conn_add_prob         = 0.5
conn_delete_prob      = 0.5
node_add_prob         = 0.2
node_delete_prob      = 0.2

[DefaultSpeciesSet]
compatibility_threshold = 3.0

[DefaultStagnation]
species_fitness_func = max
max_stagnation       = 20
species_elitism      = 2

[DefaultReproduction]
elitism            = 2
survival_threshold = 0.2
"""


def config() -> neat.Config:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "neat.cfg"
        path.write_text(CONFIG)
        return neat.Config(neat.DefaultGenome, neat.DefaultReproduction,
                           neat.DefaultSpeciesSet, neat.DefaultStagnation, str(path))


def to_neat(genome: Genome) -> neat.DefaultGenome:
    """The same network as a neat-python genome (connections in innovation order, the
    order neat-python then sums them in)."""
    g = neat.DefaultGenome(genome.key)
    for n in genome.nodes.values():
        gene = neat.genes.DefaultNodeGene(n.id)
        gene.bias, gene.response = n.bias, n.response
        gene.activation, gene.aggregation = n.activation, n.aggregation
        g.nodes[n.id] = gene
    for c in genome.sorted_connections():
        gene = neat.genes.DefaultConnectionGene((c.src, c.dst), innovation=c.innovation)
        gene.weight, gene.enabled = c.weight, c.enabled
        g.connections[(c.src, c.dst)] = gene
    return g


_episode: EpisodeConfig | None = None
_run_seed = 0
_env = None


def init_worker(episode: EpisodeConfig, run_seed: int) -> None:
    """ParallelEvaluator initializer: the episode settings of this benchmark."""
    global _episode, _run_seed
    _episode, _run_seed = episode, run_seed


def eval_genome(genome: neat.DefaultGenome, config: neat.Config) -> float:
    """A neat-python user's Walker2d fitness: the gymnasium return."""
    global _env
    if _env is None:
        _env = gymnasium.make("Walker2d-v5", max_episode_steps=_episode.max_steps,
                              terminate_when_unhealthy=_episode.terminate_when_unhealthy)
    net = neat.nn.FeedForwardNetwork.create(genome, config)
    observation, _ = _env.reset(seed=episode_seed(_run_seed, genome.key))
    total = 0.0
    while True:
        observation, reward, terminated, truncated, _ = _env.step(net.activate(observation))
        total += reward
        if terminated or truncated:
            return total
