"""Both strategies solve XOR: the engine learns, not just runs.

XOR needs a hidden node, so it exercises structural mutation, speciation and crossover
together. Configuration: neat-python's XOR example values (sigmoid, fitness 4 - squared error,
threshold 3.9) with population 150; 300 generations at most.
"""
import numpy as np
import pytest

from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.evaluation import Evaluation
from eneat_ros.neat.evolution import Evolution
from eneat_ros.neat.network import FeedForwardNetwork

XOR = [((0.0, 0.0), 0.0), ((0.0, 1.0), 1.0), ((1.0, 0.0), 1.0), ((1.0, 1.0), 0.0)]
MAX_GENERATIONS = 300


def xor_fitness(genome):
    net = FeedForwardNetwork.create(genome)
    return 4.0 - sum((net.activate(x)[0] - y) ** 2 for x, y in XOR)


def solve(strategy, seed):
    config = NeatConfig(strategy=strategy, num_inputs=2, num_outputs=1, population_size=150,
                        fitness_threshold=3.9, max_generations=MAX_GENERATIONS,
                        initial_connection_fraction=1.0)
    evo = Evolution(config, seed)
    while not evo.done:
        evo.tell([Evaluation(g.key, xor_fitness(g)) for g in evo.ask()])
    return evo


@pytest.mark.parametrize("strategy", ["eneat", "neat"])
def test_xor_is_solved_for_most_seeds(strategy):
    runs = [solve(strategy, seed) for seed in range(10)]
    solved = [r for r in runs if r.champion.fitness >= 3.9]
    assert len(solved) >= 8, [round(r.champion.fitness, 3) for r in runs]
    champion = solved[0].champion
    net = FeedForwardNetwork.create(champion)
    for x, y in XOR:
        assert abs(net.activate(x)[0] - y) < 0.5
    generations = [len(r.history) for r in solved]
    print(strategy, "generations to solve:", generations, "median", np.median(generations))
