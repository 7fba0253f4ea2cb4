"""The genome: node genes and connection genes, and their data (file and wire) format.

Node ids follow neat-python: inputs are -1..-n, outputs 0..m-1, hidden nodes m and up. Input
nodes carry no genes. Connection genes are keyed by innovation number; a genome holds at most
one connection gene per (src, dst) pair and its connections never form a cycle (feed-forward).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .activations import ACTIVATIONS, AGGREGATIONS


class GenomeError(ValueError):
    """A genome (from a file, a message or a bug) that violates the genome invariants."""


@dataclass(slots=True)
class NodeGene:
    id: int
    bias: float
    response: float
    activation: str
    aggregation: str


@dataclass(slots=True)
class ConnectionGene:
    innovation: int
    src: int
    dst: int
    weight: float
    enabled: bool


class Genome:
    """A NEAT genome. `nodes` maps node id to gene (outputs and hidden); `connections` maps
    innovation number to gene. `fitness` is None until evaluated."""

    __slots__ = ("key", "num_inputs", "num_outputs", "nodes", "connections", "fitness")

    def __init__(self, key: int, num_inputs: int, num_outputs: int,
                 nodes: dict[int, NodeGene] | None = None,
                 connections: dict[int, ConnectionGene] | None = None,
                 fitness: float | None = None):
        self.key = key
        self.num_inputs = num_inputs
        self.num_outputs = num_outputs
        self.nodes = nodes if nodes is not None else {}
        self.connections = connections if connections is not None else {}
        self.fitness = fitness

    @property
    def input_ids(self) -> list[int]:
        return list(range(-1, -self.num_inputs - 1, -1))

    @property
    def output_ids(self) -> list[int]:
        return list(range(self.num_outputs))

    def hidden_ids(self) -> list[int]:
        return sorted(k for k in self.nodes if k >= self.num_outputs)

    def sorted_connections(self) -> list[ConnectionGene]:
        """All connection genes in ascending innovation order (the order of arithmetic)."""
        return [self.connections[i] for i in sorted(self.connections)]

    def copy(self, key: int | None = None) -> "Genome":
        return Genome(self.key if key is None else key, self.num_inputs, self.num_outputs,
                      {k: NodeGene(g.id, g.bias, g.response, g.activation, g.aggregation)
                       for k, g in self.nodes.items()},
                      {k: ConnectionGene(c.innovation, c.src, c.dst, c.weight, c.enabled)
                       for k, c in self.connections.items()},
                      self.fitness)

    def size(self) -> tuple[int, int]:
        """(number of hidden nodes, number of enabled connections), as neat-python reports it."""
        return (len(self.nodes) - self.num_outputs,
                sum(1 for c in self.connections.values() if c.enabled))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Genome) and self.to_dict() == other.to_dict()

    def __repr__(self) -> str:
        hidden, enabled = self.size()
        return (f"Genome(key={self.key}, hidden={hidden}, enabled_connections={enabled}, "
                f"fitness={self.fitness})")

    # ----------------------------------------------------------------------------- data format
    def to_dict(self) -> dict:
        """Columnar, JSON-ready form. Floats survive JSON exactly (repr round-trips)."""
        nodes = [self.nodes[k] for k in sorted(self.nodes)]
        conns = self.sorted_connections()
        return {
            "key": self.key,
            "num_inputs": self.num_inputs,
            "num_outputs": self.num_outputs,
            "nodes": {
                "id": [n.id for n in nodes],
                "bias": [n.bias for n in nodes],
                "response": [n.response for n in nodes],
                "activation": [n.activation for n in nodes],
                "aggregation": [n.aggregation for n in nodes],
            },
            "connections": {
                "innovation": [c.innovation for c in conns],
                "in": [c.src for c in conns],
                "out": [c.dst for c in conns],
                "weight": [c.weight for c in conns],
                "enabled": [c.enabled for c in conns],
            },
        }

    @classmethod
    def from_dict(cls, data: object, where: str = "genome") -> "Genome":
        """Build and fully validate a genome from untrusted data; raises GenomeError naming
        the offending field."""
        if not isinstance(data, dict):
            raise GenomeError(f"{where}: expected an object, got {type(data).__name__}")
        key = _int(data, "key", where)
        num_inputs = _int(data, "num_inputs", where)
        num_outputs = _int(data, "num_outputs", where)
        if num_inputs < 1 or num_outputs < 1:
            raise GenomeError(f"{where}: num_inputs and num_outputs must be >= 1, "
                              f"got {num_inputs} and {num_outputs}")
        ncols = _columns(data, "nodes", ("id", "bias", "response", "activation", "aggregation"),
                         where)
        ccols = _columns(data, "connections", ("innovation", "in", "out", "weight", "enabled"),
                         where)
        nodes: dict[int, NodeGene] = {}
        for i, (nid, bias, resp, act, agg) in enumerate(zip(*ncols)):
            at = f"{where}.nodes[{i}]"
            nid = _as_int(nid, f"{at}.id")
            if nid < 0:
                raise GenomeError(f"{at}.id: {nid} is an input id; input nodes carry no genes")
            if nid in nodes:
                raise GenomeError(f"{at}.id: duplicate node id {nid}")
            if act not in ACTIVATIONS:
                raise GenomeError(f"{at}.activation: unknown {act!r}; "
                                  f"allowed: {sorted(ACTIVATIONS)}")
            if agg not in AGGREGATIONS:
                raise GenomeError(f"{at}.aggregation: unknown {agg!r}; "
                                  f"allowed: {sorted(AGGREGATIONS)}")
            nodes[nid] = NodeGene(nid, _finite(bias, f"{at}.bias"),
                                  _finite(resp, f"{at}.response"), act, agg)
        missing = [o for o in range(num_outputs) if o not in nodes]
        if missing:
            raise GenomeError(f"{where}.nodes: output node(s) {missing} missing")
        conns: dict[int, ConnectionGene] = {}
        pairs: set[tuple[int, int]] = set()
        for i, (inn, src, dst, w, en) in enumerate(zip(*ccols)):
            at = f"{where}.connections[{i}]"
            inn = _as_int(inn, f"{at}.innovation")
            src = _as_int(src, f"{at}.in")
            dst = _as_int(dst, f"{at}.out")
            if inn in conns:
                raise GenomeError(f"{at}.innovation: duplicate innovation {inn}")
            if not (-num_inputs <= src < 0 or src in nodes):
                raise GenomeError(f"{at}.in: unknown node {src}")
            if dst not in nodes:
                raise GenomeError(f"{at}.out: unknown node {dst}" +
                                  (" (connections into inputs are not allowed)" if dst < 0 else ""))
            if (src, dst) in pairs:
                raise GenomeError(f"{at}: second connection {src}->{dst}")
            if not isinstance(en, bool):
                raise GenomeError(f"{at}.enabled: expected a bool, got {en!r}")
            pairs.add((src, dst))
            conns[inn] = ConnectionGene(inn, src, dst, _finite(w, f"{at}.weight"), en)
        genome = cls(key, num_inputs, num_outputs, nodes, conns)
        cycle = find_cycle(genome)
        if cycle:
            raise GenomeError(f"{where}.connections: cycle {' -> '.join(map(str, cycle))}; "
                              "genomes are feed-forward")
        return genome


def find_cycle(genome: Genome) -> list[int] | None:
    """A cycle among all connection genes (enabled or not, since a disabled one may be
    re-enabled), as a node list, or None. Iterative DFS: genomes can be deep."""
    succ: dict[int, list[int]] = {}
    for c in genome.connections.values():
        succ.setdefault(c.src, []).append(c.dst)
    state: dict[int, int] = {}  # 1 on the stack, 2 done
    for root in list(succ):
        if state.get(root):
            continue
        stack = [(root, iter(succ.get(root, ())))]
        path = [root]
        state[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                state[node] = 2
                stack.pop()
                path.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                stack.append((nxt, iter(succ.get(nxt, ()))))
                path.append(nxt)
    return None


def creates_cycle(genome: Genome, src: int, dst: int) -> bool:
    """Would adding src->dst close a cycle? True iff src is reachable from dst."""
    if src == dst:
        return True
    succ: dict[int, list[int]] = {}
    for c in genome.connections.values():
        succ.setdefault(c.src, []).append(c.dst)
    seen = {dst}
    frontier = [dst]
    while frontier:
        node = frontier.pop()
        for nxt in succ.get(node, ()):
            if nxt == src:
                return True
            if nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    return False


def _int(data: dict, name: str, where: str) -> int:
    if name not in data:
        raise GenomeError(f"{where}.{name}: missing")
    return _as_int(data[name], f"{where}.{name}")


def _as_int(value: object, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise GenomeError(f"{where}: expected an integer, got {value!r}")
    return value


def _finite(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise GenomeError(f"{where}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise GenomeError(f"{where}: {value} is not finite")
    return value


def _columns(data: dict, name: str, fields: tuple[str, ...], where: str) -> list[list]:
    block = data.get(name)
    if not isinstance(block, dict):
        raise GenomeError(f"{where}.{name}: missing or not an object of columns {list(fields)}")
    cols = []
    for f in fields:
        col = block.get(f)
        if not isinstance(col, (list, tuple)):
            raise GenomeError(f"{where}.{name}.{f}: missing or not a list")
        cols.append(list(col))
    lengths = {len(c) for c in cols}
    if len(lengths) > 1:
        raise GenomeError(f"{where}.{name}: columns have different lengths "
                          f"{dict(zip(fields, map(len, cols)))}")
    return cols
