"""Crossover by historical marking (neat-python's configure_crossover).

Genes are aligned by innovation number (connections) and node id (nodes). A matching gene takes
each attribute from either parent with equal probability, and where either parent has it
disabled the child's copy is disabled with probability 0.75 (NEAT's rule, as neat-python 2.x);
disjoint and excess genes come from the fitter parent only, so the child has exactly the
fitter parent's structure.
"""
from __future__ import annotations

import numpy as np

from .genome import ConnectionGene, Genome, NodeGene


def fitter_first(a: Genome, b: Genome) -> tuple[Genome, Genome]:
    """Order two parents by fitness; on a tie the lower key counts as fitter (deterministic)."""
    if (a.fitness, -a.key) >= (b.fitness, -b.key):
        return a, b
    return b, a


def crossover(parent_a: Genome, parent_b: Genome, key: int,
              rng: np.random.Generator) -> Genome:
    fit, other = fitter_first(parent_a, parent_b)
    child = Genome(key, fit.num_inputs, fit.num_outputs)
    conn_keys = sorted(fit.connections)
    node_keys = sorted(fit.nodes)
    # One vector of coin flips per gene attribute, in a fixed order.
    conn_coins = rng.random((len(conn_keys), 3)) < (0.5, 0.5, 0.75)
    node_coins = rng.random((len(node_keys), 4)) < 0.5
    for inn, (cw, ce, disable) in zip(conn_keys, conn_coins.tolist()):
        g1 = fit.connections[inn]
        g2 = other.connections.get(inn, g1)
        enabled = (g1 if ce else g2).enabled
        if disable and not (g1.enabled and g2.enabled):
            enabled = False
        child.connections[inn] = ConnectionGene(inn, g1.src, g1.dst,
                                                (g1 if cw else g2).weight, enabled)
    for nid, (cb, cr, ca, cg) in zip(node_keys, node_coins.tolist()):
        n1 = fit.nodes[nid]
        n2 = other.nodes.get(nid, n1)
        child.nodes[nid] = NodeGene(nid, (n1 if cb else n2).bias, (n1 if cr else n2).response,
                                    (n1 if ca else n2).activation, (n1 if cg else n2).aggregation)
    return child
