"""Random genomes for tests and benchmarks: valid feed-forward genomes of many shapes.

Shared by test/ and bench/ so that the benchmarks measure the genomes the tests prove
correct.
"""
from __future__ import annotations

import numpy as np

from eneat_ros.neat.activations import ACTIVATIONS, AGGREGATIONS
from eneat_ros.neat.genome import ConnectionGene, Genome, NodeGene, creates_cycle


def random_genome(rng: np.random.Generator, key: int = 0, num_inputs: int = 17,
                  num_outputs: int = 6, hidden: int | None = None, connections: int = 60,
                  disabled: float = 0.15, activations=tuple(ACTIVATIONS),
                  aggregations=tuple(AGGREGATIONS), weight_scale: float = 1.0) -> Genome:
    """A random DAG: `hidden` hidden nodes (0..8 if None), about `connections` connection
    genes between inputs, hidden and output nodes (outputs may feed hidden nodes), a
    fraction `disabled` of them disabled, innovation numbers shuffled so that innovation
    order is not creation order."""
    if hidden is None:
        hidden = int(rng.integers(0, 9))
    ids = list(range(num_outputs)) + [num_outputs + 3 * i + int(rng.integers(3))
                                      for i in range(hidden)]
    order = [ids[i] for i in rng.permutation(len(ids))]  # a random topological order
    nodes = {nid: NodeGene(nid, float(rng.normal()), float(rng.choice([1.0, rng.normal()])),
                           str(rng.choice(activations)), str(rng.choice(aggregations)))
             for nid in ids}
    pairs = [(-1 - i, dst) for i in range(num_inputs) for dst in ids]
    pairs += [(order[a], order[b]) for a in range(len(order)) for b in range(a + 1, len(order))]
    chosen = rng.choice(len(pairs), size=min(connections, len(pairs)), replace=False)
    innovations = rng.choice(10 * len(pairs), size=len(chosen), replace=False)
    conns = {}
    for inn, p in zip(innovations.tolist(), chosen.tolist()):
        src, dst = pairs[p]
        conns[inn] = ConnectionGene(inn, src, dst, float(weight_scale * rng.normal()),
                                    bool(rng.random() >= disabled))
    return Genome(key, num_inputs, num_outputs, nodes, conns)


def initial_genome(rng: np.random.Generator, key: int = 0, num_inputs: int = 17,
                   num_outputs: int = 6, fraction: float = 0.5,
                   activation: str = "clamped") -> Genome:
    """A genome as an initial population holds it (the paper): no hidden nodes, a random
    `fraction` of the input->output connections, weights and biases N(0, 1)."""
    nodes = {o: NodeGene(o, float(rng.normal()), 1.0, activation, "sum")
             for o in range(num_outputs)}
    pairs = [(-1 - i, o) for i in range(num_inputs) for o in range(num_outputs)]
    chosen = sorted(rng.choice(len(pairs), size=round(fraction * len(pairs)),
                               replace=False).tolist())
    conns = {inn: ConnectionGene(inn, pairs[p][0], pairs[p][1], float(rng.normal()), True)
             for inn, p in enumerate(chosen)}
    return Genome(key, num_inputs, num_outputs, nodes, conns)


def evolved_genome(rng: np.random.Generator, key: int = 0, splits: int = 4, extra: int = 8,
                   activation: str = "clamped") -> Genome:
    """A genome shaped as a few generations of NEAT shape one: an initial genome, then
    `splits` connections split by a new hidden node (the old one disabled, in-weight 1, the
    out-weight the old weight) and `extra` new feed-forward connections. With the defaults,
    67 connection genes, 63 enabled."""
    g = initial_genome(rng, key, activation=activation)
    inn = max(g.connections) + 1
    for _ in range(splits):
        old = g.connections[int(rng.choice([i for i, c in g.connections.items() if c.enabled]))]
        old.enabled = False
        h = max(g.nodes) + 1
        g.nodes[h] = NodeGene(h, 0.0, 1.0, activation, "sum")
        g.connections[inn] = ConnectionGene(inn, old.src, h, 1.0, True)
        g.connections[inn + 1] = ConnectionGene(inn + 1, h, old.dst, old.weight, True)
        inn += 2
    sources = [-1 - i for i in range(g.num_inputs)] + g.hidden_ids()
    targets = g.hidden_ids() + list(range(g.num_outputs))
    pairs = {(c.src, c.dst) for c in g.connections.values()}
    while extra:
        src, dst = int(rng.choice(sources)), int(rng.choice(targets))
        if (src, dst) not in pairs and not creates_cycle(g, src, dst):
            g.connections[inn] = ConnectionGene(inn, src, dst, float(rng.normal()), True)
            pairs.add((src, dst))
            inn += 1
            extra -= 1
    return g
