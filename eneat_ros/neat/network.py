"""Feed-forward networks compiled from genomes: a scalar reference and a batched evaluator.

The order of arithmetic is part of the genome format (DESIGN.md): a node's value is
``activation(bias + response * aggregation([w * value(src) ...]))`` with the incoming terms in
ascending innovation order and `sum` the sequential float64 sum from 0.0. `FeedForwardNetwork`
is that definition written plainly, on Python floats with the functions of `activations.py`.
`BatchedNetworks` evaluates many networks at once, compiled by numba, and is bit-identical to
it: Walker2d is chaotic, so a one-ulp difference in an action becomes a different gait within
a few hundred steps, and "close" would make fitness depend on which evaluator ran.
"""
from __future__ import annotations

import math
from typing import Sequence

import numba
import numpy as np

from .activations import ACTIVATIONS, AGGREGATIONS
from .genome import Genome, GenomeError

__all__ = ["CompiledNetwork", "compile_genome", "FeedForwardNetwork", "BatchedNetworks"]


# Activation and aggregation codes of the packed rows.
_ACT_NAMES = ("clamped", "identity", "sigmoid", "tanh", "sin", "gauss", "relu", "abs",
              "square", "cube")
_AGG_NAMES = ("sum", "product", "max", "min", "mean")
assert set(_ACT_NAMES) == set(ACTIVATIONS) and set(_AGG_NAMES) == set(AGGREGATIONS), \
    "an activation or aggregation without a code"
_ACT_CODE = {name: code for code, name in enumerate(_ACT_NAMES)}
_AGG_CODE = {name: code for code, name in enumerate(_AGG_NAMES)}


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
        return [(nid, floats[j], floats[n + j], _ACT_NAMES[ints[2 + j]],
                 _AGG_NAMES[ints[2 + n + j]],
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


# ------------------------------------------------------------------------------- batched
# The kernel computes every node as FeedForwardNetwork does, on float64 scalars in the same
# order, with Python's comparisons for the clipping (NaN gives the upper bound, as
# `max(lo, min(hi, nan))` does). numba's math.exp/tanh/sin are the C library's, as Python's
# are. `**` is not: numba and LLVM turn z ** 2 and pow(z, 2.0) into multiplications, which
# round differently from the C library's pow that Python's float ** calls, so the kernel
# calls glibc's pow under its other name, powf64, which the compiler does not recognise. A
# slot whose square or cube overflows (where Python raises OverflowError) reports it
# instead of raising.
_pow = numba.types.ExternalFunction("powf64", numba.float64(numba.float64, numba.float64))

(_CLAMPED, _IDENTITY, _SIGMOID, _TANH, _SIN, _GAUSS, _RELU, _ABS, _SQUARE,
 _CUBE) = range(len(_ACT_NAMES))
_SUM, _PRODUCT, _MAX, _MIN, _MEAN = range(len(_AGG_NAMES))


@numba.njit(cache=True)
def _clip(z, lo, hi):
    z = z if z < hi else hi
    return z if z > lo else lo


@numba.njit(cache=True)
def _activation(code, z):
    """(value, overflowed)."""
    if code == _CLAMPED:
        return _clip(z, -1.0, 1.0), False
    if code == _IDENTITY:
        return z, False
    if code == _SIGMOID:
        return 1.0 / (1.0 + math.exp(-_clip(5.0 * z, -60.0, 60.0))), False
    if code == _TANH:
        return math.tanh(_clip(2.5 * z, -60.0, 60.0)), False
    if code == _SIN:
        return math.sin(_clip(5.0 * z, -60.0, 60.0)), False
    if code == _GAUSS:
        return math.exp(-5.0 * _pow(_clip(z, -3.4, 3.4), 2.0)), False
    if code == _RELU:
        return (z if z > 0.0 else 0.0), False
    if code == _ABS:
        return abs(z), False
    y = _pow(z, 2.0 if code == _SQUARE else 3.0)
    return y, math.isinf(y) and not math.isinf(z)


@numba.njit(cache=True)
def _aggregate(code, ints, floats, values, src, weight, lo, hi):
    """Terms lo..hi-1 (value index ints[src + t], weight floats[weight + t]) as
    activations.py aggregates them: sums from 0.0, the product from 1.0, max/min keep the
    first of equal items and never take a later NaN, empty max/min/mean give 0.0."""
    if code == _SUM or code == _MEAN:
        total = 0.0
        for t in range(lo, hi):
            total = total + floats[weight + t] * values[ints[src + t]]
        if code == _SUM:
            return total
        return total / (hi - lo) if hi > lo else 0.0
    if code == _PRODUCT:
        total = 1.0
        for t in range(lo, hi):
            total = total * (floats[weight + t] * values[ints[src + t]])
        return total
    if hi == lo:
        return 0.0
    best = floats[weight + lo] * values[ints[src + lo]]
    for t in range(lo + 1, hi):
        term = floats[weight + t] * values[ints[src + t]]
        if (term > best) if code == _MAX else (term < best):
            best = term
    return best


@numba.njit(cache=True)
def evaluate_slot(ints, floats, values, num_inputs, out):
    """One slot's network (its rows, laid out as CompiledNetwork's) on the inputs in
    values[:num_inputs]: node values go after them, the outputs into `out`. Returns False
    if an activation overflowed (the outputs are then NaN). An empty slot outputs 0.0."""
    n, terms = ints[0], ints[1]
    if n == 0:
        out[:] = 0.0
        return True
    act, agg, first = 2, 2 + n, 2 + 2 * n
    src, outputs = first + n + 1, first + n + 1 + terms
    ok = True
    for j in range(n):
        z = _aggregate(ints[agg + j], ints, floats, values, src, 2 * n,
                       ints[first + j], ints[first + j + 1])
        value, overflowed = _activation(ints[act + j], floats[j] + floats[n + j] * z)
        ok = ok and not overflowed
        values[num_inputs + j] = value
    for o in range(out.size):
        out[o] = values[ints[outputs + o]] if ok else math.nan
    return ok


@numba.njit(cache=True, nogil=True)
def _activate(ints, floats, values, inputs, out, overflow):
    nin = inputs.shape[1]
    for k in range(inputs.shape[0]):
        values[k, :nin] = inputs[k]
        if not evaluate_slot(ints[k], floats[k], values[k], nin, out[k]):
            overflow[k] = True


class BatchedNetworks:
    """K networks evaluated together, one per slot, bit-identical to FeedForwardNetwork.

    Why this shape: a rollout loads a new network into a slot the moment that slot's
    episode ends (early in evolution, several slots every step), so loading must be cheap
    and touch nothing but that slot, and a step must be one call whatever K is. A slot holds
    its network's two packed rows (CompiledNetwork) that the compiled kernel walks node by
    node; the rows' capacities grow, with headroom, when a network does not fit. `evaluate_slot` and `arrays` let a caller fuse the networks into a larger
    kernel of its own (the rollout does: observation, networks and controls in one call).

    `overflow[k]` turns True when an activation overflowed in slot k (`square`/`cube` of a
    huge value, where the scalar code raises OverflowError); that slot's outputs are then
    NaN. Loading a network clears it.
    """

    def __init__(self, slots: int, num_inputs: int, num_outputs: int):
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.slots, self.num_inputs, self.num_outputs = slots, num_inputs, num_outputs
        self.overflow = np.zeros(slots, bool)
        self._ints = np.zeros((slots, 2), np.int64)      # [0, 0]: an empty slot
        self._floats = np.zeros((slots, 0))
        self._values = np.zeros((slots, num_inputs))

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ints, floats, values), [K, ...] each, row k for `evaluate_slot`; valid until the
        next `set` (which may grow them)."""
        return self._ints, self._floats, self._values

    def set(self, slot: int, net: CompiledNetwork | None) -> None:
        """Load `net` into `slot`; None empties it (its outputs read 0.0)."""
        self.overflow[slot] = False
        if net is None:
            self._ints[slot, :2] = 0
            return
        if net.num_inputs != self.num_inputs or net.num_outputs != self.num_outputs:
            raise GenomeError(f"network {net.key}: {net.num_inputs} inputs and "
                              f"{net.num_outputs} outputs, the batch has {self.num_inputs} "
                              f"and {self.num_outputs}")
        ints, floats = net.ints, net.floats
        self._ints = _room(self._ints, len(ints))
        self._floats = _room(self._floats, len(floats))
        self._values = _room(self._values, self.num_inputs + len(net.node_ids))
        self._ints[slot, :len(ints)] = ints
        self._floats[slot, :len(floats)] = floats

    def activate(self, inputs: np.ndarray) -> np.ndarray:
        """Outputs [K, n_out] of every slot for float64 inputs [K, n_in]."""
        inputs = np.ascontiguousarray(inputs, np.float64)
        if inputs.shape != (self.slots, self.num_inputs):
            raise ValueError(f"inputs of shape {inputs.shape}, expected "
                             f"{(self.slots, self.num_inputs)}")
        out = np.empty((self.slots, self.num_outputs))
        _activate(self._ints, self._floats, self._values, inputs, out, self.overflow)
        return out


def _room(rows: np.ndarray, width: int) -> np.ndarray:
    """`rows`, or a copy with room for `width` columns and half as many again."""
    if width <= rows.shape[1]:
        return rows
    grown = np.zeros((rows.shape[0], width + width // 2), rows.dtype)
    grown[:, :rows.shape[1]] = rows
    return grown
