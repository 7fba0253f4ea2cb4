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
from .genome import Genome


class DistanceTable:
    def __init__(self, genomes: list[Genome], config: NeatConfig):
        self.keys = [g.key for g in genomes]
        self.row = {k: i for i, k in enumerate(self.keys)}
        self._cw = config.compatibility_weight_coefficient
        self._cd = config.compatibility_disjoint_coefficient
        # Flatten every gene of every genome into columns (one pass each, no per-gene numpy
        # calls), then scatter into dense [genome, gene] matrices in one go.
        conns = [c for g in genomes for c in g.connections.values()]
        nodes = [nd for g in genomes for nd in g.nodes.values()]
        codes: dict[str, int] = {}
        self._c_has, self._c_val = _dense(
            [len(g.connections) for g in genomes], [c.innovation for c in conns],
            [(c.weight, c.enabled) for c in conns], 2)
        self._n_has, self._n_val = _dense(
            [len(g.nodes) for g in genomes], [nd.id for nd in nodes],
            [(nd.bias, nd.response, codes.setdefault(nd.activation, len(codes)),
              codes.setdefault(nd.aggregation, len(codes))) for nd in nodes], 4)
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


def _dense(counts: list[int], ids: list[int], values: list[tuple], width: int):
    """(present[genome, gene], values[genome, gene, width]) from per-genome gene lists."""
    rows = np.repeat(np.arange(len(counts)), counts)
    columns, cols = np.unique(np.asarray(ids, dtype=np.int64), return_inverse=True)
    has = np.zeros((len(counts), len(columns)), bool)
    val = np.zeros((len(counts), len(columns), width))
    has[rows, cols] = True
    val[rows, cols] = np.asarray(values, float).reshape(-1, width)
    return has, val


def distance(a: Genome, b: Genome, config: NeatConfig) -> float:
    return float(DistanceTable([a, b], config).from_row(0)[1])
