"""Feed-forward networks compiled from genomes: a scalar reference and a batched evaluator.

The order of arithmetic is part of the genome format (DESIGN.md): a node's value is
``activation(bias + response * aggregation([w * value(src) ...]))`` with the incoming terms in
ascending innovation order and `sum` the sequential float64 sum from 0.0. `FeedForwardNetwork`
is that definition written plainly, on Python floats with the functions of `activations.py`.
`batched.BatchedNetworks` evaluates many networks at once, compiled by numba, and is
bit-identical to it: Walker2d is chaotic, so a one-ulp difference in an action becomes a
different gait within a few hundred steps, and "close" would make fitness depend on which
evaluator ran.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .activations import ACTIVATIONS, AGGREGATIONS
from .genome import Genome, GenomeError

__all__ = ["CompiledNetwork", "compile_genome", "FeedForwardNetwork"]


# The codes of activations and aggregations in the packed rows: a name's position.
ACTIVATION_CODES = ("clamped", "identity", "sigmoid", "tanh", "sin", "gauss", "relu", "abs",
              "square", "cube")
AGGREGATION_CODES = ("sum", "product", "max", "min", "mean")
assert set(ACTIVATION_CODES) == set(ACTIVATIONS), "an activation without a code"
assert set(AGGREGATION_CODES) == set(AGGREGATIONS), "an aggregation without a code"
_ACT_CODE = {name: code for code, name in enumerate(ACTIVATION_CODES)}
_AGG_CODE = {name: code for code, name in enumerate(AGGREGATION_CODES)}


class CompiledNetwork:
    """The part of a genome that computes the outputs, in evaluation order, packed as the
    batched kernel reads it (two rows, so that loading a network into a batch slot is two
    copies):

        ints   = [n, T, activation codes (n), aggregation codes (n), each node's first term
                  and the end (n + 1), the terms' value indices (T), the outputs' (n_out)]
        floats = [biases (n), responses (n), the terms' weights (T)]

    Value index v is input v for v < num_inputs, else node v - num_inputs; a node's terms
    are its enabled incoming connections in ascending innovation order. `node_ids[j]` is
    node j's id in the genome.
    """

    __slots__ = ("key", "num_inputs", "num_outputs", "node_ids", "ints", "floats")

    def __init__(self, key, num_inputs, num_outputs, node_ids, ints, floats):
        self.key = key
        self.num_inputs = num_inputs
        self.num_outputs = num_outputs
        self.node_ids = node_ids
        self.ints = ints
        self.floats = floats

    @property
    def nodes(self) -> list[tuple]:
        """Node j as ``(node_id, bias, response, activation, aggregation, sources,
        weights)``, unpacked."""
        ints, floats = self.ints.tolist(), self.floats.tolist()
        n, first = ints[0], 2 + 2 * ints[0]
        src, weight = first + n + 1, 2 * n
        return [(nid, floats[j], floats[n + j], ACTIVATION_CODES[ints[2 + j]],
                 AGGREGATION_CODES[ints[2 + n + j]],
                 tuple(ints[src + ints[first + j]:src + ints[first + j + 1]]),
                 tuple(floats[weight + ints[first + j]:weight + ints[first + j + 1]]))
                for j, nid in enumerate(self.node_ids)]

    @property
    def outputs(self) -> tuple[int, ...]:
        """The value index of each output node."""
        return tuple(self.ints[len(self.ints) - self.num_outputs:].tolist())


def compile_genome(genome: Genome, num_inputs: int | None = None,
                   num_outputs: int | None = None) -> CompiledNetwork:
    """Check `genome` and keep the nodes the outputs depend on, in a topological order.

    Genome.from_dict validates untrusted data, but genomes built in code (a mutation bug, a
    hand-made test genome) reach here unchecked, and an evaluator must fail on one genome
    with a message rather than compute garbage or crash a batch. Raises GenomeError.
    """
    nin, nout = genome.num_inputs, genome.num_outputs
    if num_inputs is not None and nin != num_inputs:
        raise GenomeError(f"genome {genome.key}: has {nin} inputs, expected {num_inputs}")
    if num_outputs is not None and nout != num_outputs:
        raise GenomeError(f"genome {genome.key}: has {nout} outputs, expected {num_outputs}")
    if nin < 1 or nout < 1:
        raise GenomeError(f"genome {genome.key}: needs at least one input and one output")
    genes = genome.nodes
    isfinite = math.isfinite
    for nid, g in genes.items():
        if (g.id != nid or nid < 0 or not (isfinite(g.bias) and isfinite(g.response)) or
                g.activation not in ACTIVATIONS or g.aggregation not in AGGREGATIONS):
            raise GenomeError(f"genome {genome.key}: node {nid}: " + _node_problem(nid, g))
    missing = [o for o in range(nout) if o not in genes]
    if missing:
        raise GenomeError(f"genome {genome.key}: output node(s) {missing} missing")

    incoming: dict[int, list] = {nid: [] for nid in genes}   # enabled connections
    conns = genome.connections
    for inn in sorted(conns):
        c = conns[inn]
        src = c.src
        if not ((-nin <= src < 0 or src in genes) and c.dst in genes and isfinite(c.weight)):
            raise GenomeError(f"genome {genome.key}: connection {inn}: " +
                              _connection_problem(c, nin, genes))
        if c.enabled:
            incoming[c.dst].append(c)

    # Depth-first from every node (not only from the outputs: a cycle that feeds no output
    # still breaks the feed-forward invariant), in post-order, which is topological.
    done: set[int] = set()
    order: list[int] = []
    for root in genes:
        if root in done:
            continue
        stack = [(root, iter(incoming[root]))]
        on_stack = {root}
        while stack:
            nid, it = stack[-1]
            for c in it:
                src = c.src
                if src < 0 or src in done:
                    continue
                if src in on_stack:
                    path = [n for n, _ in stack]
                    cycle = path[path.index(src):] + [src]
                    raise GenomeError(f"genome {genome.key}: enabled connections form a cycle "
                                      f"{' <- '.join(map(str, cycle))}")
                stack.append((src, iter(incoming[src])))
                on_stack.add(src)
                break
            else:
                stack.pop()
                on_stack.discard(nid)
                done.add(nid)
                order.append(nid)

    required = set(range(nout))
    frontier = list(required)
    while frontier:
        for c in incoming[frontier.pop()]:
            if c.src >= 0 and c.src not in required:
                required.add(c.src)
                frontier.append(c.src)

    index = {-1 - i: i for i in range(nin)}
    node_ids, acts, aggs, first, srcs, biases, responses, weights = [], [], [], [0], [], [], \
        [], []
    for nid in order:
        if nid in required:
            index[nid] = nin + len(node_ids)
            node_ids.append(nid)
            g = genes[nid]
            acts.append(_ACT_CODE[g.activation])
            aggs.append(_AGG_CODE[g.aggregation])
            biases.append(g.bias)
            responses.append(g.response)
            for c in incoming[nid]:
                srcs.append(index[c.src])
                weights.append(c.weight)
            first.append(len(srcs))
    ints = np.array([len(node_ids), len(srcs), *acts, *aggs, *first, *srcs,
                     *[index[o] for o in range(nout)]], np.int64)
    return CompiledNetwork(genome.key, nin, nout, tuple(node_ids), ints,
                           np.array(biases + responses + weights, np.float64))


def _node_problem(nid: int, g) -> str:
    if g.id != nid:
        return f"its gene says id {g.id}"
    if nid < 0:
        return "an input id; input nodes carry no genes"
    if not (math.isfinite(g.bias) and math.isfinite(g.response)):
        return f"non-finite bias or response ({g.bias}, {g.response})"
    return f"unknown activation {g.activation!r} or aggregation {g.aggregation!r}"


def _connection_problem(c, nin: int, genes) -> str:
    if not (-nin <= c.src < 0 or c.src in genes):
        return f"comes from unknown node {c.src}"
    if c.dst not in genes:
        return f"goes to unknown or input node {c.dst}"
    return f"non-finite weight {c.weight}"


class FeedForwardNetwork:
    """The reference evaluator: the genome semantics on Python floats, one node at a time."""

    __slots__ = ("num_inputs", "num_outputs", "_nodes", "_outputs")

    def __init__(self, compiled: CompiledNetwork):
        self.num_inputs = compiled.num_inputs
        self.num_outputs = compiled.num_outputs
        self._nodes = [(ACTIVATIONS[act], AGGREGATIONS[agg], bias, resp, srcs, ws)
                       for _, bias, resp, act, agg, srcs, ws in compiled.nodes]
        self._outputs = compiled.outputs

    @classmethod
    def create(cls, genome: Genome, num_inputs: int | None = None,
               num_outputs: int | None = None) -> "FeedForwardNetwork":
        return cls(compile_genome(genome, num_inputs, num_outputs))

    def activate(self, inputs: Sequence[float]) -> list[float]:
        if len(inputs) != self.num_inputs:
            raise ValueError(f"expected {self.num_inputs} inputs, got {len(inputs)}")
        values = [float(v) for v in inputs]
        for act, agg, bias, resp, srcs, ws in self._nodes:
            values.append(act(bias + resp * agg([w * values[s] for s, w in zip(srcs, ws)])))
        return [values[i] for i in self._outputs]
