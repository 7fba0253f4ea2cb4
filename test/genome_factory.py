"""Hand-made genomes for tests: spell out exactly the genes a test is about."""
from __future__ import annotations

from eneat_ros.neat.genome import ConnectionGene, Genome, NodeGene


def make_genome(key: int = 0, connections=(), hidden=(), num_inputs: int = 2,
                num_outputs: int = 1, fitness: float | None = None, bias: float = 0.0,
                activation: str = "identity") -> Genome:
    """connections: (innovation, src, dst, weight[, enabled]) tuples; hidden: node ids."""
    g = Genome(key, num_inputs, num_outputs, fitness=fitness)
    for nid in list(range(num_outputs)) + list(hidden):
        g.nodes[nid] = NodeGene(nid, bias, 1.0, activation, "sum")
    for c in connections:
        inn, src, dst, w = c[:4]
        enabled = c[4] if len(c) > 4 else True
        g.connections[inn] = ConnectionGene(inn, src, dst, float(w), enabled)
    return g
