"""Crossover by historical marking (neat-python's configure_crossover).

Genes are aligned by innovation number (connections) and node id (nodes). A matching gene takes
each attribute from either parent with equal probability, and where either parent has it
disabled the child's copy is disabled with probability 0.75 (NEAT's rule, as neat-python 2.x);
disjoint and excess genes come from the fitter parent only, so the child has exactly the
fitter parent's structure.
"""
from __future__ import annotations

import numpy as np

from .genome import Genome


def fitter_first(a: Genome, b: Genome) -> tuple[Genome, Genome]:
    """Order two parents by fitness; on a tie the lower key counts as fitter (deterministic)."""
    if (a.fitness, -a.key) >= (b.fitness, -b.key):
        return a, b
    return b, a


def crossover(parent_a: Genome, parent_b: Genome, key: int,
              rng: np.random.Generator) -> Genome:
    fit, other = fitter_first(parent_a, parent_b)
    # Start from a copy of the fitter parent, then let matching genes take attributes from the
    # other parent: one vector of coin flips per attribute, matching genes in key order.
    child = fit.copy(key)
    child.fitness = None
    matching = [inn for inn in sorted(fit.connections) if inn in other.connections]
    for inn, (cw, ce, cd) in zip(matching, rng.random((len(matching), 3)).tolist()):
        mine, theirs = child.connections[inn], other.connections[inn]
        both_enabled = mine.enabled and theirs.enabled
        if cw >= 0.5:
            mine.weight = theirs.weight
        if ce >= 0.5:
            mine.enabled = theirs.enabled
        if cd < 0.75 and not both_enabled:
            mine.enabled = False
    shared = [nid for nid in sorted(fit.nodes) if nid in other.nodes]
    for nid, (cb, cr, ca, cg) in zip(shared, rng.random((len(shared), 4)).tolist()):
        mine, theirs = child.nodes[nid], other.nodes[nid]
        if cb >= 0.5:
            mine.bias = theirs.bias
        if cr >= 0.5:
            mine.response = theirs.response
        if ca >= 0.5:
            mine.activation = theirs.activation
        if cg >= 0.5:
            mine.aggregation = theirs.aggregation
    return child
