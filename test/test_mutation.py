"""Mutation invariants over many random mutations: feed-forward, consistent markings."""
import numpy as np

from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.genome import Genome, find_cycle
from eneat_ros.neat.innovation import InnovationTracker
from eneat_ros.neat.mutation import initial_genome, mutate, mutate_add_node
from genome_factory import make_genome

# Aggressive structural rates, so that every kind of mutation happens often.
WILD = NeatConfig(num_inputs=4, num_outputs=3, node_add_prob=0.5, node_delete_prob=0.3,
                  conn_add_prob=0.9, conn_delete_prob=0.3, enabled_mutate_rate=0.2,
                  activation_options=("clamped", "tanh", "relu"), activation_mutate_rate=0.3,
                  aggregation_options=("sum", "max", "product"), aggregation_mutate_rate=0.3,
                  initial_connection_fraction=0.5)


def test_initial_population_has_half_the_connections_and_no_hidden_nodes():
    cfg = NeatConfig(num_inputs=17, num_outputs=6, initial_connection_fraction=0.5)
    tracker = InnovationTracker(17, 6)
    rng = np.random.default_rng(3)
    genomes = [initial_genome(k, rng, cfg, tracker) for k in range(50)]
    assert all(len(g.connections) == 51 for g in genomes)            # round(0.5 * 102)
    assert all(g.hidden_ids() == [] for g in genomes)
    assert len({frozenset(g.connections) for g in genomes}) == 50     # randomly scattered
    weights = np.array([c.weight for g in genomes for c in g.connections.values()])
    assert abs(weights.mean()) < 0.1 and 0.9 < weights.std() < 1.1


def test_many_mutations_keep_every_invariant():
    rng = np.random.default_rng(11)
    tracker = InnovationTracker(4, 3)
    population = [initial_genome(k, rng, WILD, tracker) for k in range(30)]
    pair_of = {}
    for generation in range(40):
        tracker.new_generation()
        for g in population:
            mutate(g, rng, WILD, tracker)
            assert find_cycle(g) is None
            assert Genome.from_dict(g.to_dict()) == g        # ids, endpoints, values valid
            for c in g.connections.values():
                # An innovation number always denotes the same src->dst, in every genome.
                assert pair_of.setdefault(c.innovation, (c.src, c.dst)) == (c.src, c.dst)
                assert c.src in g.nodes or -g.num_inputs <= c.src < 0
                assert c.dst in g.nodes
            assert all(-30 <= c.weight <= 30 for c in g.connections.values())
    hidden = sum(len(g.hidden_ids()) for g in population)
    assert hidden > 0, "node additions should have happened"


def test_same_split_in_one_generation_gets_the_same_markings():
    cfg = NeatConfig(num_inputs=2, num_outputs=1)
    tracker = InnovationTracker(2, 1)
    a = make_genome(1, [(0, -1, 0, 0.5)])
    b = make_genome(2, [(0, -1, 0, -0.7)])
    rng = np.random.default_rng(0)
    mutate_add_node(a, rng, cfg, tracker)
    mutate_add_node(b, rng, cfg, tracker)
    assert set(a.connections) == set(b.connections) == {0, 2, 3}
    assert a.hidden_ids() == b.hidden_ids() == [1]
    assert not a.connections[0].enabled
    assert a.connections[2].weight == 1.0 and a.connections[3].weight == 0.5
    tracker.new_generation()
    c = make_genome(3, [(0, -1, 0, 0.5)])
    mutate_add_node(c, rng, cfg, tracker)
    assert c.hidden_ids() == [2] and set(c.connections) == {0, 4, 5}, \
        "the same split in a later generation is a new innovation"


def test_deleting_a_node_removes_its_connections():
    from eneat_ros.neat.mutation import mutate_delete_node
    g = make_genome(1, [(0, -1, 0, 1.0, False), (2, -1, 1, 1.0), (3, 1, 0, 1.0)], hidden=[1])
    mutate_delete_node(g, np.random.default_rng(0))
    assert g.hidden_ids() == [] and set(g.connections) == {0}
    mutate_delete_node(g, np.random.default_rng(0))    # nothing left to delete: no-op
    assert set(g.nodes) == {0}
