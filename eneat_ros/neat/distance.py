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

GeneArrays = tuple  # (innovations, [weight, enabled], node ids, [bias, response, act, agg])


def gene_arrays(genome: Genome) -> GeneArrays:
    conns = list(genome.connections.values())
    nodes = list(genome.nodes.values())
    return (np.fromiter((c.innovation for c in conns), np.int64, len(conns)),
            np.array([(c.weight, c.enabled) for c in conns], float).reshape(-1, 2),
            np.fromiter((n.id for n in nodes), np.int64, len(nodes)),
            np.array([(n.bias, n.response, _CODES[n.activation], _CODES[n.aggregation])
                      for n in nodes], float).reshape(-1, 4))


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
        disjoint = count + count[r] - 2 * both.sum(axis=1)
        diff = np.abs(val[:, mine] - val[r, mine])
        # Numeric attributes count their difference, categorical ones count 1 if they differ.
        per_gene = diff[..., :numeric].sum(axis=-1) + (diff[..., numeric:] != 0).sum(axis=-1)
        attr = np.where(both, per_gene, 0.0).sum(axis=1)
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
    """(present[genome, gene], values[genome, gene, width]) from per-genome gene arrays."""
    rows = np.repeat(np.arange(len(ids)), [len(i) for i in ids])
    columns, cols = np.unique(np.concatenate(ids), return_inverse=True)
    width = values[0].shape[1]
    has = np.zeros((len(ids), len(columns)), bool)
    val = np.zeros((len(ids), len(columns), width))
    has[rows, cols] = True
    val[rows, cols] = np.concatenate(values)
    return has, val


def distance(a: Genome, b: Genome, config: NeatConfig) -> float:
    return float(DistanceTable([a, b], config).from_row(0)[1])
