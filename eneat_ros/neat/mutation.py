"""Creating and mutating genomes, following neat-python's DefaultGenome semantics.

Structural mutations (add/delete node, add/delete connection) each fire with their own
probability, in that order, then every gene's attributes are mutated. Reproduction mutates the
attributes of a whole brood at once (each gene's draws are independent, so this is the same
distribution as child by child, at a cost per gene rather than per genome). Random numbers are
drawn as vectors in a fixed order (genomes in brood order, genes in key order), so mutation
depends only on the generator's state, never on dict order or timing.
"""
from __future__ import annotations

from itertools import compress

import numpy as np

from .config import NeatConfig
from .genome import ConnectionGene, Genome, NodeGene, creates_cycle
from .innovation import InnovationTracker


def _clamp(value: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, value))


def new_float(rng: np.random.Generator, config: NeatConfig, attr: str) -> float:
    """A fresh value of `attr` ('weight', 'bias', 'response'): N(init_mean, init_stdev), clamped."""
    value = rng.normal(getattr(config, f"{attr}_init_mean"), getattr(config, f"{attr}_init_stdev"))
    return _clamp(float(value), getattr(config, f"{attr}_min_value"),
                  getattr(config, f"{attr}_max_value"))


def new_node(node_id: int, rng: np.random.Generator, config: NeatConfig) -> NodeGene:
    return NodeGene(node_id, new_float(rng, config, "bias"), new_float(rng, config, "response"),
                    config.activation_default, config.aggregation_default)


def initial_genome(key: int, rng: np.random.Generator, config: NeatConfig,
                   tracker: InnovationTracker) -> Genome:
    """No hidden nodes; a random `initial_connection_fraction` of the input->output connections
    (the paper: half, randomly scattered), random weights."""
    genome = Genome(key, config.num_inputs, config.num_outputs)
    for o in genome.output_ids:
        genome.nodes[o] = new_node(o, rng, config)
    pairs = [(i, o) for i in genome.input_ids for o in genome.output_ids]
    count = round(config.initial_connection_fraction * len(pairs))
    chosen = sorted(rng.choice(len(pairs), size=count, replace=False)) if count else []
    for index in chosen:
        src, dst = pairs[index]
        inn = tracker.initial_connection(src, dst)
        genome.connections[inn] = ConnectionGene(inn, src, dst, new_float(rng, config, "weight"),
                                                 True)
    return genome


def mutate(genome: Genome, rng: np.random.Generator, config: NeatConfig,
           tracker: InnovationTracker) -> None:
    """Mutate in place: structure first, then attributes (neat-python's order)."""
    mutate_structure(genome, rng, config, tracker)
    mutate_attributes([genome], rng, config)


def mutate_structure(genome: Genome, rng: np.random.Generator, config: NeatConfig,
                     tracker: InnovationTracker) -> None:
    if rng.random() < config.node_add_prob:
        mutate_add_node(genome, rng, config, tracker)
    if rng.random() < config.node_delete_prob:
        mutate_delete_node(genome, rng)
    if rng.random() < config.conn_add_prob:
        mutate_add_connection(genome, rng, config, tracker)
    if rng.random() < config.conn_delete_prob:
        mutate_delete_connection(genome, rng)


def mutate_add_node(genome: Genome, rng: np.random.Generator, config: NeatConfig,
                    tracker: InnovationTracker) -> None:
    """Split a random connection a->b into a->new (weight 1) and new->b (the old weight); the
    old connection is disabled, so the network's function is nearly unchanged."""
    if not genome.connections:
        return
    innovations = sorted(genome.connections)
    conn = genome.connections[innovations[rng.integers(len(innovations))]]
    node_id, in_inn, out_inn = tracker.split(conn.innovation)
    if node_id in genome.nodes or in_inn in genome.connections or out_inn in genome.connections:
        return  # this genome already made this very split this generation
    conn.enabled = False
    genome.nodes[node_id] = new_node(node_id, rng, config)
    genome.connections[in_inn] = ConnectionGene(in_inn, conn.src, node_id, 1.0, True)
    genome.connections[out_inn] = ConnectionGene(out_inn, node_id, conn.dst, conn.weight, True)


def mutate_delete_node(genome: Genome, rng: np.random.Generator) -> None:
    """Remove a random hidden node and every connection touching it."""
    hidden = genome.hidden_ids()
    if not hidden:
        return
    node_id = hidden[rng.integers(len(hidden))]
    del genome.nodes[node_id]
    for inn in [i for i, c in genome.connections.items() if node_id in (c.src, c.dst)]:
        del genome.connections[inn]


def mutate_add_connection(genome: Genome, rng: np.random.Generator, config: NeatConfig,
                          tracker: InnovationTracker) -> None:
    """Connect a random input or hidden node to a random hidden or output node (neat-python
    2.x: outputs are never sources), unless the pair exists or it would close a cycle."""
    targets = sorted(genome.nodes)
    dst = targets[rng.integers(len(targets))]
    sources = genome.hidden_ids() + genome.input_ids
    src = sources[rng.integers(len(sources))]
    if any(c.src == src and c.dst == dst for c in genome.connections.values()):
        return
    if creates_cycle(genome, src, dst):
        return
    inn = tracker.connection(src, dst)
    if inn in genome.connections:
        return
    genome.connections[inn] = ConnectionGene(inn, src, dst, new_float(rng, config, "weight"), True)


def mutate_delete_connection(genome: Genome, rng: np.random.Generator) -> None:
    if genome.connections:
        innovations = sorted(genome.connections)
        del genome.connections[innovations[rng.integers(len(innovations))]]


def _mutate_floats(values: np.ndarray, rng: np.random.Generator, config: NeatConfig,
                   attr: str) -> np.ndarray:
    """neat-python's FloatAttribute.mutate_value, vectorised: with probability mutate_rate
    add N(0, mutate_power), else with probability replace_rate draw a fresh value."""
    n = len(values)
    roll = rng.random(n)
    # One call, the same numbers as drawing N(0, 1) then N(init_mean, init_stdev).
    normal = rng.standard_normal(2 * n)
    noise = normal[:n] * getattr(config, f"{attr}_mutate_power")
    fresh = (getattr(config, f"{attr}_init_mean") +
             getattr(config, f"{attr}_init_stdev") * normal[n:])
    rate = getattr(config, f"{attr}_mutate_rate")
    replace = getattr(config, f"{attr}_replace_rate")
    out = np.where(roll < rate, values + noise, np.where(roll < rate + replace, fresh, values))
    return out.clip(getattr(config, f"{attr}_min_value"), getattr(config, f"{attr}_max_value"))


def _mutate_choices(current: list[str], rng: np.random.Generator, rate: float,
                    options: tuple[str, ...]) -> list[str]:
    roll = rng.random(len(current)).tolist()
    # A single option needs no draw (and numpy's integers(1) consumes none).
    picks = (rng.integers(len(options), size=len(current)).tolist() if len(options) > 1
             else [0] * len(current))
    return [options[p] if r < rate else c for c, r, p in zip(current, roll, picks)]


def mutate_attributes(genomes: list[Genome], rng: np.random.Generator,
                      config: NeatConfig) -> None:
    """Mutate every gene's attributes, vectorised over all genes of `genomes` (a whole brood at
    once, so the cost is per gene, not per genome): genomes in list order, genes in key order."""
    conns = [c for genome in genomes for c in genome.sorted_connections()]
    if conns:
        weights = _mutate_floats(np.array([c.weight for c in conns]), rng, config, "weight")
        toggles = rng.random(len(conns)) < config.enabled_mutate_rate
        for c, w in zip(conns, weights.tolist()):
            c.weight = w
        for c in compress(conns, toggles.tolist()):
            c.enabled = not c.enabled
    nodes = [genome.nodes[k] for genome in genomes for k in sorted(genome.nodes)]
    biases = _mutate_floats(np.array([n.bias for n in nodes]), rng, config, "bias")
    responses = _mutate_floats(np.array([n.response for n in nodes]), rng, config, "response")
    acts = _mutate_choices([n.activation for n in nodes], rng, config.activation_mutate_rate,
                           config.activation_options)
    aggs = _mutate_choices([n.aggregation for n in nodes], rng, config.aggregation_mutate_rate,
                           config.aggregation_options)
    for n, b, r, a, g in zip(nodes, biases.tolist(), responses.tolist(), acts, aggs):
        n.bias, n.response, n.activation, n.aggregation = b, r, a, g
