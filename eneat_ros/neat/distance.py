"""Genomic (compatibility) distance, neat-python's definition, vectorised over a population.

For two genomes, over node genes and over connection genes separately:
    (c_w * sum of attribute differences of matching genes + c_d * number of disjoint genes)
    / number of genes of the larger genome
where a node's attribute difference is |Δbias| + |Δresponse| + [activation differs] +
[aggregation differs] and a connection's is |Δweight| + [enabled differs]. The genome distance
is the node part plus the connection part.

Speciation needs the distance of every genome to a handful of representatives; a
`DistanceTable` lays the population out as dense gene matrices once so that each
representative's distances to everyone are a few numpy operations, not thousands of Python
loops.
"""
from __future__ import annotations

import numpy as np

from .config import NeatConfig
from .activations import ACTIVATIONS, AGGREGATIONS
from .genome import Genome


# Fixed codes for activation and aggregation names, so a genome's gene arrays can be built
# once and reused (each column compares only with itself).
_CODES = {name: i for i, name in enumerate(sorted(ACTIVATIONS) + sorted(AGGREGATIONS))}

GeneArrays = tuple  # (innovations, [weights, enabled], node ids, [biases, responses, acts, aggs])


def gene_arrays(genome: Genome) -> GeneArrays:
    """A genome's genes as arrays, one row per attribute (the layout `_dense` scatters)."""
    conns = genome.connections.values()
    nodes = genome.nodes.values()
    return (np.array(list(genome.connections), np.int64),
            np.array([[c.weight for c in conns], [c.enabled for c in conns]], float),
            np.array(list(genome.nodes), np.int64),
            np.array([[n.bias for n in nodes], [n.response for n in nodes],
                      [_CODES[n.activation] for n in nodes],
                      [_CODES[n.aggregation] for n in nodes]], float))


class DistanceTable:
    """`cache` maps genome keys to their gene arrays; a genome never changes once it has
    been evaluated, so speciation reuses the parents' arrays from one generation to the next
    (missing entries are added)."""

    def __init__(self, genomes: list[Genome], config: NeatConfig,
                 cache: dict[int, GeneArrays] | None = None):
        self.keys = [g.key for g in genomes]
        self.row = {k: i for i, k in enumerate(self.keys)}
        self._cw = config.compatibility_weight_coefficient
        self._cd = config.compatibility_disjoint_coefficient
        cache = {} if cache is None else cache
        arrays = []
        for g in genomes:
            if g.key not in cache:
                cache[g.key] = gene_arrays(g)
            arrays.append(cache[g.key])
        self._c_has, self._c_val = _dense([a[0] for a in arrays], [a[1] for a in arrays])
        self._n_has, self._n_val = _dense([a[2] for a in arrays], [a[3] for a in arrays])
        self._c_count = self._c_has.sum(axis=1)
        self._n_count = self._n_has.sum(axis=1)

    @staticmethod
    def _part(has, val, count, r, numeric: int, cw: float, cd: float) -> np.ndarray:
        # Only the columns of row r's own genes can match; disjoint genes follow from counts.
        mine = np.flatnonzero(has[r])
        both = has[:, mine]
        disjoint = count + count[r] - 2 * np.count_nonzero(both, axis=1)
        # Numeric attributes count their difference, categorical ones count 1 if they differ.
        per_gene = np.abs(val[0][:, mine] - val[0][r, mine])
        for attribute in val[1:numeric]:
            per_gene += np.abs(attribute[:, mine] - attribute[r, mine])
        per_gene += sum(attribute[:, mine] != attribute[r, mine] for attribute in val[numeric:])
        attr = np.multiply(per_gene, both, out=per_gene).sum(axis=1)    # matching genes only
        largest = np.maximum(count, count[r])
        with np.errstate(invalid="ignore", divide="ignore"):
            out = (cw * attr + cd * disjoint) / largest
        return np.where(largest > 0, out, 0.0)

    def from_row(self, r: int) -> np.ndarray:
        """Distances from genome row r to every genome in the table."""
        return (self._part(self._n_has, self._n_val, self._n_count, r, 2, self._cw, self._cd) +
                self._part(self._c_has, self._c_val, self._c_count, r, 1, self._cw, self._cd))

    def from_key(self, key: int) -> np.ndarray:
        return self.from_row(self.row[key])


def _dense(ids: list[np.ndarray], values: list[np.ndarray]):
    """(present[genome, gene], values[attribute, genome, gene]) from per-genome gene arrays."""
    rows = np.repeat(np.arange(len(ids)), [len(i) for i in ids])
    columns, cols = np.unique(np.concatenate(ids), return_inverse=True)
    has = np.zeros((len(ids), len(columns)), bool)
    val = np.zeros((len(values[0]), len(ids), len(columns)))
    has[rows, cols] = True
    val[:, rows, cols] = np.concatenate(values, axis=1)
    return has, val


def distance(a: Genome, b: Genome, config: NeatConfig) -> float:
    return float(DistanceTable([a, b], config).from_row(0)[1])
