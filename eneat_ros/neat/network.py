"""Feed-forward networks compiled from genomes: a scalar reference and a batched evaluator.

The order of arithmetic is part of the genome format (DESIGN.md): a node's value is
``activation(bias + response * aggregation([w * value(src) ...]))`` with the incoming terms in
ascending innovation order and `sum` the sequential float64 sum from 0.0. `FeedForwardNetwork`
is that definition written plainly, on Python floats with the functions of `activations.py`.
`BatchedNetworks` evaluates many networks at once and is bit-identical to it: Walker2d is
chaotic, so a one-ulp difference in an action becomes a different gait within a few hundred
steps, and "close" would make fitness depend on which evaluator ran.
"""
from __future__ import annotations

import math
from itertools import chain
from typing import Sequence

import numpy as np

from .activations import ACTIVATIONS, AGGREGATIONS
from .genome import Genome, GenomeError

__all__ = ["CompiledNetwork", "compile_genome", "FeedForwardNetwork", "BatchedNetworks"]


class CompiledNetwork:
    """The part of a genome that computes the outputs, in evaluation order.

    `nodes[i]` is ``(node_id, bias, response, activation, aggregation, sources, weights)`` where
    `sources` are indices into the value vector (inputs first, then `nodes` in order) and the
    terms are in ascending innovation order. `levels[i]` is the node's depth: 1 plus the
    deepest of its sources, inputs being 0, so nodes of one level are independent of each
    other; the batched evaluator processes a level at a time. `outputs[j]` is the value index
    of output node j.
    """

    __slots__ = ("key", "num_inputs", "num_outputs", "nodes", "levels", "outputs")

    def __init__(self, key, num_inputs, num_outputs, nodes, levels, outputs):
        self.key = key
        self.num_inputs = num_inputs
        self.num_outputs = num_outputs
        self.nodes = nodes
        self.levels = levels
        self.outputs = outputs

    @property
    def depth(self) -> int:
        return max(self.levels)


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

    in_src: dict[int, list[int]] = {nid: [] for nid in genes}
    in_w: dict[int, list[float]] = {nid: [] for nid in genes}
    conns = genome.connections
    for inn in sorted(conns):
        c = conns[inn]
        src, dst, w = c.src, c.dst, c.weight
        if not ((-nin <= src < 0 or src in genes) and dst in genes and isfinite(w)):
            raise GenomeError(f"genome {genome.key}: connection {inn}: " +
                              _connection_problem(c, nin, genes))
        if c.enabled:
            in_src[dst].append(src)
            in_w[dst].append(w)

    # Depth-first from every node (not only from the outputs: a cycle that feeds no output
    # still breaks the feed-forward invariant), in post-order, which is topological.
    level: dict[int, int] = {}
    order: list[int] = []
    for root in genes:
        if root in level:
            continue
        stack = [(root, iter(in_src[root]))]
        on_stack = {root}
        while stack:
            nid, it = stack[-1]
            for src in it:
                if src < 0 or src in level:
                    continue
                if src in on_stack:
                    path = [n for n, _ in stack]
                    cycle = path[path.index(src):] + [src]
                    raise GenomeError(f"genome {genome.key}: enabled connections form a cycle "
                                      f"{' <- '.join(map(str, cycle))}")
                stack.append((src, iter(in_src[src])))
                on_stack.add(src)
                break
            else:
                stack.pop()
                on_stack.discard(nid)
                level[nid] = 1 + max([level[s] for s in in_src[nid] if s >= 0], default=0)
                order.append(nid)

    required = set(range(nout))
    frontier = list(required)
    while frontier:
        for src in in_src[frontier.pop()]:
            if src >= 0 and src not in required:
                required.add(src)
                frontier.append(src)

    index = {-1 - i: i for i in range(nin)}
    nodes = []
    levels = []
    for nid in order:
        if nid in required:
            index[nid] = nin + len(nodes)
            g = genes[nid]
            nodes.append((nid, g.bias, g.response, g.activation, g.aggregation,
                          tuple([index[s] for s in in_src[nid]]), tuple(in_w[nid])))
            levels.append(level[nid])
    return CompiledNetwork(genome.key, nin, nout, nodes, levels,
                           tuple([index[o] for o in range(nout)]))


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
# Activations computed over arrays with exactly the scalar definitions' arithmetic. The
# clipping is `max(lo, min(hi, z))` written with the same comparisons (`np.where`, never
# np.clip/np.minimum, which propagate NaN where Python's `min`/`max` do not), and the libm
# call stays `math`'s, mapped over the elements: numpy's SIMD exp/tanh/sin differ from it in
# the last bit. gauss, square and cube (`**` is libm's pow, which may raise OverflowError)
# run the reference function element by element.
def _clip(z, lo, hi):
    z = np.where(z < hi, z, hi)
    return np.where(z > lo, z, lo)


def _math(f, z):
    return np.fromiter(map(f, z.reshape(-1).tolist()), np.float64, z.size).reshape(z.shape)


_VECTOR = {
    "clamped": lambda z: _clip(z, -1.0, 1.0),
    "relu": lambda z: np.where(z > 0.0, z, 0.0),
    "abs": np.abs,
    "sigmoid": lambda z: 1.0 / (1.0 + _math(math.exp, -_clip(5.0 * z, -60.0, 60.0))),
    "tanh": lambda z: _math(math.tanh, _clip(2.5 * z, -60.0, 60.0)),
    "sin": lambda z: _math(math.sin, _clip(5.0 * z, -60.0, 60.0)),
}
# Activation code 0 marks an unused node position, 1 is identity (nothing to do).
_ACT_NAMES = ["", "identity"] + sorted(a for a in ACTIVATIONS if a != "identity")
_ACT_CODE = {a: i for i, a in enumerate(_ACT_NAMES)}
_AGG_NAMES = ["sum"] + sorted(a for a in AGGREGATIONS if a != "sum")
_AGG_CODE = {a: i for i, a in enumerate(_AGG_NAMES)}
_PRODUCT, _MAX, _MIN, _MEAN = (_AGG_CODE[a] for a in ("product", "max", "min", "mean"))


class _Pack:
    """A network in the batched evaluator's terms, independent of any batch's capacities.

    Within a level, nodes are sorted by decreasing number of terms, so that the nodes having
    a term of rank r are a prefix j < counts[l][r]: a rank's terms then need only as many
    positions as the level's nodes that have that many terms.
    """

    __slots__ = ("widths", "counts", "t_lvl", "t_rank", "t_j", "t_col", "t_w",
                 "n_lvl", "n_j", "n_col", "n_bias", "n_resp", "n_code", "out_col")

    def __init__(self, net: CompiledNetwork):
        nin, nodes, n = net.num_inputs, net.nodes, len(net.nodes)
        deg = np.fromiter((len(node[5]) for node in nodes), np.intp, n)
        lvl = np.array(net.levels, np.intp) - 1
        order = np.lexsort((-deg, lvl))          # by level, then by decreasing degree
        in_order = lvl[order]
        self.n_j = np.empty(n, np.intp)
        self.n_j[order] = np.arange(n) - np.searchsorted(in_order, in_order)
        self.n_lvl = lvl
        t_node = np.repeat(np.arange(n), deg)
        self.t_rank = np.arange(len(t_node)) - np.repeat(np.cumsum(deg) - deg, deg)
        self.t_lvl = lvl[t_node]
        self.t_j = self.n_j[t_node]
        # value index v of the compiled network is column v (an input) or v + 2 (a node,
        # after the two constant columns)
        self.t_col = np.fromiter(chain.from_iterable(node[5] for node in nodes), np.intp,
                                 len(t_node))
        self.t_col += (self.t_col >= nin) * 2
        self.t_w = np.fromiter(chain.from_iterable(node[6] for node in nodes), np.float64,
                               len(t_node))
        self.n_col = np.arange(nin + 2, nin + 2 + n, dtype=np.intp)
        self.n_bias = np.fromiter((node[1] for node in nodes), np.float64, n)
        self.n_resp = np.fromiter((node[2] for node in nodes), np.float64, n)
        self.n_code = np.array([_ACT_CODE[node[3]] for node in nodes] +
                               [_AGG_CODE[node[4]] for node in nodes], np.intp)
        self.n_code = np.concatenate((self.n_code, deg))
        self.out_col = np.array([o if o < nin else o + 2 for o in net.outputs], np.intp)
        depth = net.depth
        self.widths = np.bincount(lvl, minlength=depth).tolist()
        rmax = int(deg.max()) if n else 0
        per_rank = np.bincount(self.t_lvl * rmax + self.t_rank,
                               minlength=depth * rmax).reshape(depth, rmax).tolist()
        self.counts = [[c for c in row if c] for row in per_rank]


class _Layout:
    """Capacities and where everything sits in a slot's three rows.

    idx row: every level's terms (rank-major: rank r of level l is `widths[l][r]` positions
    from `term_off[l][r]`), then every level's node destinations (`node_off[l]` + j), then
    the outputs. float row: the weights at the terms' positions, then biases and responses
    at the nodes'. code row: activation, aggregation and term count per node position.
    """

    def __init__(self, nodes: list[int], widths: list[list[int]], num_outputs: int):
        self.nodes, self.widths = nodes, widths   # per level: node capacity, per-rank widths
        self.levels = []      # per level: (term start, per-rank offsets, node start, nodes)
        t = 0
        rmax = max(len(w) for w in widths)
        self.term_off = np.zeros((len(widths), rmax), np.intp)
        for l, ws in enumerate(widths):
            offs = [t + sum(ws[:r]) for r in range(len(ws))]
            self.term_off[l, :len(ws)] = offs
            self.levels.append([t, offs, 0, nodes[l]])
            t += sum(ws)
        self.terms = t
        self.total_nodes = sum(nodes)
        self.node_off = np.cumsum([0] + nodes[:-1]).astype(np.intp)
        for l, lev in enumerate(self.levels):
            lev[2] = int(self.node_off[l])
        self.idx_size = t + self.total_nodes + num_outputs
        self.f_size = t + 2 * self.total_nodes
        self.code_size = 3 * self.total_nodes

    def fits(self, pack: _Pack) -> bool:
        if len(pack.widths) > len(self.nodes):
            return False
        for have, need, hw, nc in zip(self.nodes, pack.widths, self.widths, pack.counts):
            if need > have or len(nc) > len(hw) or any(c > h for c, h in zip(nc, hw)):
                return False
        return True

    def grown(self, pack: _Pack, num_outputs: int) -> "_Layout":
        """Room for `pack` too, with headroom, so that a population that slowly grows
        re-packs rarely."""
        more = lambda have, need: have if need <= have else need + need // 2
        L = max(len(self.nodes), len(pack.widths))
        nodes, widths = [], []
        for l in range(L):
            hn = self.nodes[l] if l < len(self.nodes) else 0
            hw = self.widths[l] if l < len(self.widths) else []
            nn = pack.widths[l] if l < len(pack.widths) else 0
            nw = pack.counts[l] if l < len(pack.counts) else []
            R = max(len(hw), len(nw))
            hw, nw = hw + [0] * (R - len(hw)), nw + [0] * (R - len(nw))
            nodes.append(max(1, more(hn, nn)))
            widths.append([min(more(h, n), nodes[-1]) for h, n in zip(hw, nw)] or [1])
        return _Layout(nodes, widths, num_outputs)


class BatchedNetworks:
    """K networks evaluated together, one per slot, bit-identical to FeedForwardNetwork.

    Why this layout: a rollout loads a new network into a slot the moment that slot's
    episode ends (early in evolution, several slots every step), so loading must touch
    nothing but that slot, and a step must cost a number of numpy calls independent of K.

    - Values live in one matrix [K, C]: the inputs, a constant 0.0 column, a scratch
      column, then the slot's nodes in evaluation order.
    - A slot's whole network is three fixed-size rows (indices, floats, codes; see
      _Layout), so loading it is a few vectorised writes into that slot's rows.
    - Nodes are grouped by level (depth), the unit of parallelism: per level, a step does
      one gather of every term of every slot, one multiply, one add per rank (term r of
      every node at once: the sequential sum, elementwise across slots and nodes), the
      bias/response, the activations, and one scatter into the value matrix.
    - Padding is exact: an unused term is weight 0.0 times the 0.0 column, and adding +0.0
      to a sum that started at +0.0 changes no bit (such a sum is never -0.0). Unused node
      positions write to the scratch column. Aggregations other than sum are computed with
      masks over the real terms, in the order the scalar code uses.
    - Capacities grow, with headroom, when a network does not fit, re-packing every slot
      once; the levels and ranks a step processes follow the networks loaded now.

    `overflow[k]` turns True when a reference activation raised OverflowError in slot k
    (`square`/`cube` of a huge value, where the scalar code raises too); that slot's outputs
    are then NaN.
    """

    _ZERO, _TRASH = 0, 1  # constant columns, right after the inputs

    def __init__(self, slots: int, num_inputs: int, num_outputs: int):
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.slots, self.num_inputs, self.num_outputs = slots, num_inputs, num_outputs
        self._loaded: list[_Pack | None] = [None] * slots
        self.overflow = np.zeros(slots, bool)
        self._allocate(_Layout([num_outputs], [[num_outputs]], num_outputs), columns=8)

    def _allocate(self, lay: _Layout, columns: int) -> None:
        K, nin = self.slots, self.num_inputs
        self._lay = lay
        self._ncols = C = nin + 2 + columns
        self._values = np.zeros((K, C))
        self._flat = self._values.reshape(-1)
        self._base = np.arange(K, dtype=np.intp) * C
        T, N = lay.terms, lay.total_nodes
        tmpl = np.full(lay.idx_size, nin + self._ZERO, np.intp)
        tmpl[T:T + N] = nin + self._TRASH
        self._idx_tmpl = tmpl
        self._idx = tmpl + self._base[:, None]
        self._f = np.zeros((K, lay.f_size))
        self._code = np.zeros((K, lay.code_size), np.intp)
        self._views = []
        for (t0, offs, n0, J), ws in zip(lay.levels, lay.widths):
            t1 = t0 + sum(ws)
            self._views.append((
                self._idx[:, t0:t1], self._f[:, t0:t1], [(o - t0, w) for o, w in zip(offs, ws)],
                self._idx[:, T + n0:T + n0 + J],
                self._f[:, T + n0:T + n0 + J], self._f[:, T + N + n0:T + N + n0 + J],
                self._code[:, n0:n0 + J], self._code[:, N + n0:N + n0 + J],
                self._code[:, 2 * N + n0:2 * N + n0 + J]))
        self._plan = None

    # ------------------------------------------------------------------ loading
    def set(self, slot: int, net: CompiledNetwork | None) -> None:
        """Load `net` into `slot`; None empties it (its outputs read 0.0)."""
        self.overflow[slot] = False
        self._plan = None
        if net is None:
            self._loaded[slot] = None
            self._idx[slot] = self._idx_tmpl + self._base[slot]
            self._f[slot] = 0.0
            self._code[slot] = 0
            return
        if net.num_inputs != self.num_inputs or net.num_outputs != self.num_outputs:
            raise GenomeError(f"network {net.key}: {net.num_inputs} inputs and "
                              f"{net.num_outputs} outputs, the batch has {self.num_inputs} "
                              f"and {self.num_outputs}")
        pack = _Pack(net)
        self._loaded[slot] = pack
        if not self._lay.fits(pack) or len(net.nodes) + 2 + self.num_inputs > self._ncols:
            self._allocate(self._lay.grown(pack, self.num_outputs),
                           max(self._ncols - self.num_inputs - 2, len(net.nodes) * 3 // 2))
            for k, p in enumerate(self._loaded):
                if p is not None:
                    self._write(k, p)
        else:
            self._write(slot, pack)

    def _write(self, slot: int, p: _Pack) -> None:
        lay = self._lay
        T, N = lay.terms, lay.total_nodes
        base = self._base[slot]
        tpos = lay.term_off[p.t_lvl, p.t_rank] + p.t_j
        npos = lay.node_off[p.n_lvl] + p.n_j
        idx, f, code = self._idx[slot], self._f[slot], self._code[slot]
        np.add(self._idx_tmpl, base, out=idx)
        idx[tpos] = p.t_col + base
        idx[T + npos] = p.n_col + base
        idx[T + N:] = p.out_col + base
        f[:] = 0.0
        f[tpos] = p.t_w
        f[T + npos] = p.n_bias
        f[T + N + npos] = p.n_resp
        code[:] = 0
        code[np.concatenate((npos, npos + N, npos + 2 * N))] = p.n_code

    def _make_plan(self) -> list:
        """What a step does at each level given the networks loaded now. Built lazily, so
        that several loads between two steps cost one rebuild."""
        plan = []
        for src, w, ranks, dst, bias, resp, act, agg, nterms in self._views:
            counts = np.bincount(act.reshape(-1), minlength=len(_ACT_NAMES))
            if not counts[1:].any():
                break  # deeper than every loaded network
            R = int(nterms.max())
            ranks = ranks[:R]
            end = ranks[-1][0] + ranks[-1][1] if R else 0
            present = [c for c in range(2, len(_ACT_NAMES)) if counts[c]]
            acts = []
            for code in present:
                name = _ACT_NAMES[code]
                # A vectorised activation may run over unused positions too.
                whole = len(present) == 1 and counts[1] == 0 and name in _VECTOR
                acts.append((name, None if whole else np.flatnonzero(act.reshape(-1) == code)))
            aggs = None
            if agg.any():
                flat_agg = agg.reshape(-1)
                aggs = (nterms, ranks, [(int(c), np.flatnonzero(flat_agg == c))
                                        for c in np.unique(flat_agg) if c])
            plan.append((src[:, :end], w[:, :end], ranks, dst, bias, resp, acts, aggs))
        return plan

    # ------------------------------------------------------------------ evaluation
    def activate(self, inputs: np.ndarray) -> np.ndarray:
        """Outputs [K, n_out] of every slot for float64 inputs [K, n_in]."""
        if self._plan is None:
            self._plan = self._make_plan()
        with np.errstate(all="ignore"):  # Python floats overflow to inf silently, too
            return self._activate(inputs)

    def _activate(self, inputs: np.ndarray) -> np.ndarray:
        flat = self._flat
        self._values[:, :self.num_inputs] = inputs
        for src, w, ranks, dst, bias, resp, acts, aggs in self._plan:
            terms = flat.take(src)
            np.multiply(w, terms, out=terms)
            z = np.zeros(dst.shape)
            for o, n in ranks:   # the sequential sum from 0.0, one rank at a time
                part = z[:, :n]
                np.add(part, terms[:, o:o + n], out=part)
            if aggs is not None:
                z = _other_aggregations(z, terms, *aggs)
            np.multiply(resp, z, out=z)
            np.add(bias, z, out=z)
            for name, where in acts:
                if where is None:
                    z = _VECTOR[name](z)
                else:
                    zf = z.reshape(-1)
                    zf[where] = (_VECTOR[name](zf[where]) if name in _VECTOR else
                                 self._elementwise(name, zf[where], where, z.shape[1]))
            flat[dst] = z
        return flat.take(self._idx[:, self._lay.idx_size - self.num_outputs:])

    def _elementwise(self, name: str, z: np.ndarray, where: np.ndarray, width: int):
        f = ACTIVATIONS[name]
        values = z.tolist()
        try:
            return np.array([f(v) for v in values])
        except OverflowError:
            out = np.empty(len(values))
            for i, v in enumerate(values):
                try:
                    out[i] = f(v)
                except OverflowError:
                    out[i] = math.nan
                    self.overflow[where[i] // width] = True
            return out


def _other_aggregations(acc: np.ndarray, terms: np.ndarray, nterms: np.ndarray, ranks: list,
                        groups: list) -> np.ndarray:
    """Product, max, min and mean for the nodes that use them, as activations.py defines
    them: `max`/`min` keep the first of equal items and skip a later NaN, like Python's
    builtins; an empty list gives 0.0, an empty product 1.0. `where` indexes nodes as
    slot * J + j; rank r of node j is term column ranks[r][0] + j when j < ranks[r][1]."""
    K, J = acc.shape
    out = acc.reshape(-1).copy()
    n_all = nterms.reshape(-1)
    for code, where in groups:
        n = n_all[where]
        if code == _MEAN:
            out[where] = np.where(n > 0, out[where] / np.maximum(n, 1), 0.0)
            continue
        slot, j = np.divmod(where, J)
        # term r of these nodes; positions past a node's count are masked out below
        t = [terms[slot, o + np.minimum(j, max(w - 1, 0))] for o, w in ranks]
        if code == _PRODUCT:
            cur = np.ones(len(where))
            for r in range(len(t)):
                cur = np.where(r < n, cur * t[r], cur)
        else:
            cur = t[0].copy() if t else np.zeros(len(where))
            for r in range(1, len(t)):
                better = t[r] > cur if code == _MAX else t[r] < cur
                cur = np.where((r < n) & better, t[r], cur)
            cur = np.where(n > 0, cur, 0.0)
        out[where] = cur
    return out.reshape(K, J)
