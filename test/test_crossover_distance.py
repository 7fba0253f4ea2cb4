"""Crossover by innovation number and the compatibility distance, on hand-made genomes."""
import numpy as np
import pytest

from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.crossover import crossover
from eneat_ros.neat.distance import DistanceTable, distance
from genome_factory import make_genome


def parents():
    fit = make_genome(1, [(0, -1, 0, 1.0), (1, -2, 0, 2.0), (3, -1, 2, 3.0), (4, 2, 0, 4.0)],
                      hidden=[2], fitness=10.0)
    weak = make_genome(2, [(0, -1, 0, -1.0), (1, -2, 0, -2.0, False), (5, -2, 3, 5.0),
                           (6, 3, 0, 6.0)], hidden=[3], fitness=1.0)
    return fit, weak


def test_child_has_the_fitter_parents_structure_and_mixed_matching_genes():
    fit, weak = parents()
    seen = {0: set(), 1: set()}
    for seed in range(200):
        child = crossover(weak, fit, 99, np.random.default_rng(seed))
        assert child.key == 99
        assert set(child.connections) == {0, 1, 3, 4}     # disjoint/excess from the fitter
        assert set(child.nodes) == {0, 2}
        assert child.connections[3].weight == 3.0 and child.connections[4].weight == 4.0
        for inn in (0, 1):
            seen[inn].add(child.connections[inn].weight)
    assert seen == {0: {1.0, -1.0}, 1: {2.0, -2.0}}       # matching: from either parent


def test_distance_by_hand():
    cfg = NeatConfig(compatibility_weight_coefficient=0.5, compatibility_disjoint_coefficient=1.0)
    fit, weak = parents()
    # Nodes: 0 matches (same attributes), 2 and 3 disjoint -> (0 + 1*2) / 2 = 1.0
    # Connections: 0 matches |1-(-1)| = 2; 1 matches |2-(-2)| + 1 (enabled differs) = 5;
    # 3,4,5,6 disjoint -> (0.5*7 + 1*4) / 4 = 1.875
    assert distance(fit, weak, cfg) == pytest.approx(1.0 + 1.875)
    assert distance(fit, fit, cfg) == 0.0
    assert distance(fit, weak, cfg) == distance(weak, fit, cfg)


def test_table_agrees_with_pairwise_distance():
    cfg = NeatConfig()
    fit, weak = parents()
    third = make_genome(3, [(0, -1, 0, 0.25)], activation="tanh")
    table = DistanceTable([fit, weak, third], cfg)
    for i, a in enumerate([fit, weak, third]):
        row = table.from_row(i)
        for j, b in enumerate([fit, weak, third]):
            assert row[j] == pytest.approx(distance(a, b, cfg))
    # third's output node differs in activation: node part = 0.5 * 1 / 1 for fit vs third
    # (plus nodes 2: disjoint) -> (0.5 + 1) / 2
    assert table.from_key(3)[0] == pytest.approx(
        (0.5 + 1) / 2 + (0.5 * 0.75 + 3) / 4)
