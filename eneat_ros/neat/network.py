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

    __slots__ = ("key", "num_inputs", "num_outputs", "nodes", "levels", "outputs", "_rows")

    def __init__(self, key, num_inputs, num_outputs, nodes, levels, outputs):
        self._rows = None   # BatchedNetworks' packed rows, and the layout they are for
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


class _Packed:
    """Networks in the batched evaluator's terms, vectorised over all of them at once (a
    generation packs in a few dozen numpy calls, not a few dozen per network).

    Within a level, a network's nodes are sorted by decreasing number of terms, so that the
    nodes having a term of rank r are a prefix j < count: a rank's terms then need only as
    many positions as there are nodes with that many terms. `widths[l]` and `counts[l, r]`
    are the most nodes per level and terms per (level, rank) any of the networks needs.
    """

    def __init__(self, nets: Sequence[CompiledNetwork], nin: int):
        G = len(nets)
        n_per = np.fromiter((len(net.nodes) for net in nets), np.intp, G)
        nodes = [node for net in nets for node in net.nodes]
        N = len(nodes)
        self.net = np.repeat(np.arange(G), n_per)
        self.lvl = np.fromiter(chain.from_iterable(net.levels for net in nets), np.intp, N) - 1
        self.deg = np.fromiter((len(node[5]) for node in nodes), np.intp, N)
        L, R = int(self.lvl.max()) + 1, int(self.deg.max())
        order = np.lexsort((-self.deg, self.lvl, self.net))
        group = (self.net * L + self.lvl)[order]
        first = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
        self.j = np.empty(N, np.intp)
        self.j[order] = np.arange(N) - np.repeat(first, np.diff(np.r_[first, N]))
        self.local = np.arange(N) - np.repeat(np.cumsum(n_per) - n_per, n_per)
        t_node = np.repeat(np.arange(N), self.deg)
        T = len(t_node)
        self.t_rank = np.arange(T) - np.repeat(np.cumsum(self.deg) - self.deg, self.deg)
        self.t_net, self.t_lvl, self.t_j = self.net[t_node], self.lvl[t_node], self.j[t_node]
        # value index v of a compiled network is column v (an input) or v + 2 (a node,
        # after the two constant columns)
        self.t_col = np.fromiter(chain.from_iterable(node[5] for node in nodes), np.intp, T)
        self.t_col += (self.t_col >= nin) * 2
        self.t_w = np.fromiter(chain.from_iterable(node[6] for node in nodes), np.float64, T)
        self.bias = np.fromiter((node[1] for node in nodes), np.float64, N)
        self.resp = np.fromiter((node[2] for node in nodes), np.float64, N)
        self.act = np.fromiter((_ACT_CODE[node[3]] for node in nodes), np.intp, N)
        self.agg = np.fromiter((_AGG_CODE[node[4]] for node in nodes), np.intp, N)
        self.out_col = np.array([net.outputs for net in nets], np.intp)
        self.out_col += (self.out_col >= nin) * 2
        self.widths = np.bincount(self.net * L + self.lvl, minlength=G * L).reshape(G, L).max(0)
        counts = np.bincount((self.t_net * L + self.t_lvl) * R + self.t_rank,
                             minlength=G * L * R).reshape(G, L, R)
        self.counts = counts.max(0)
        self.nodes = int(n_per.max())
        # What a step plan must provide for each network: its ranks per level, and its one
        # activation (-1 if it mixes several, or uses other aggregations than sum).
        starts = np.cumsum(n_per) - n_per
        lo, hi = np.minimum.reduceat(self.act, starts), np.maximum.reduceat(self.act, starts)
        single = np.where((lo == hi) & (np.maximum.reduceat(self.agg, starts) == 0), lo, -1)
        depth = np.maximum.reduceat(self.lvl, starts) + 1
        self.needs = [(int(a), tuple(r[:d])) for a, r, d in
                      zip(single.tolist(), (counts > 0).sum(2).tolist(), depth.tolist())]


class _Layout:
    """Capacities, and where everything sits in a slot's three rows.

    idx row: every level's terms (rank-major: rank r of level l has `ranks[l, r]` positions
    from `term_off[l, r]`), then every level's node destinations (`node_off[l]` + j), then
    the outputs. float row: the weights at the terms' positions, then the biases and the
    responses at the nodes'. code row: activation, aggregation and term count per node.
    Two layouts with equal capacities have equal `key`s, so rows packed for one suit both.
    """

    def __init__(self, nodes: np.ndarray, ranks: np.ndarray, columns: int, nin: int,
                 nout: int):
        self.nodes, self.ranks, self.columns = nodes, ranks, columns   # [L], [L, R], int
        self.nin = nin
        self.key = (tuple(nodes.tolist()), tuple(map(tuple, ranks.tolist())), columns)
        sizes = ranks.sum(1)
        start = np.cumsum(sizes) - sizes
        within = np.cumsum(ranks, axis=1) - ranks
        self.term_off = start[:, None] + within
        self.terms = T = int(sizes.sum())
        self.node_off = np.cumsum(nodes) - nodes
        self.total_nodes = N = int(nodes.sum())
        self.levels = [(int(start[l]), [(int(o), int(w)) for o, w in zip(within[l], ranks[l])
                                        if w], int(self.node_off[l]), int(nodes[l]))
                       for l in range(len(nodes))]
        self.idx_tmpl = np.full(T + N + nout, nin + BatchedNetworks._ZERO, np.intp)
        self.idx_tmpl[T:T + N] = nin + BatchedNetworks._TRASH
        self.f_size, self.code_size = T + 2 * N, 3 * N

    def fits(self, p: _Packed) -> bool:
        L, R = p.counts.shape
        if L > len(self.nodes) or p.nodes > self.columns:
            return False
        have = np.zeros((L, max(R, self.ranks.shape[1])), np.intp)
        have[:, :self.ranks.shape[1]] = self.ranks[:L]
        return bool((p.widths <= self.nodes[:L]).all() and (p.counts <= have[:, :R]).all())

    def grown(self, p: _Packed, nin: int, nout: int) -> "_Layout":
        """Room for `p` too, with headroom, so that a population that slowly grows
        re-packs rarely."""
        L = max(len(self.nodes), p.counts.shape[0])
        R = max(self.ranks.shape[1], p.counts.shape[1])
        pad = lambda a, shape: np.pad(a, [(0, n - m) for n, m in zip(shape, a.shape)])
        more = lambda have, need: np.where(need > have, need + need // 2, have)
        nodes = np.maximum(more(pad(self.nodes, (L,)), pad(p.widths, (L,))), 1)
        ranks = np.minimum(more(pad(self.ranks, (L, R)), pad(p.counts, (L, R))),
                           nodes[:, None])
        columns = self.columns if p.nodes <= self.columns else p.nodes + p.nodes // 2
        return _Layout(nodes, ranks, columns, nin, nout)

    def rows(self, p: _Packed) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The three rows of every packed network, [G, ...] each (indices without the
        slot's offset)."""
        G = len(p.out_col)
        T, N = self.terms, self.total_nodes
        tpos = self.term_off[p.t_lvl, p.t_rank] + p.t_j
        npos = self.node_off[p.lvl] + p.j
        idx = np.repeat(self.idx_tmpl[None], G, axis=0)
        idx[p.t_net, tpos] = p.t_col
        idx[p.net, T + npos] = self.nin + 2 + p.local
        idx[:, T + N:] = p.out_col
        f = np.zeros((G, self.f_size))
        f[p.t_net, tpos] = p.t_w
        f[p.net, T + npos] = p.bias
        f[p.net, T + N + npos] = p.resp
        code = np.zeros((G, self.code_size), np.intp)
        code[p.net, npos] = p.act
        code[p.net, N + npos] = p.agg
        code[p.net, 2 * N + npos] = p.deg
        return idx, f, code


class BatchedNetworks:
    """K networks evaluated together, one per slot, bit-identical to FeedForwardNetwork.

    Why this layout: a rollout loads a new network into a slot the moment that slot's
    episode ends (early in evolution, several slots every step), so loading must be cheap
    and touch nothing but that slot, and a step must cost a number of numpy calls
    independent of K.

    - Values live in one matrix [K, C]: the inputs, a constant 0.0 column, a scratch
      column, then the slot's nodes in evaluation order.
    - A slot's whole network is three fixed-size rows (indices, floats, codes; see
      _Layout). `preload` packs many networks' rows at once, vectorised, and caches them on
      the networks; `set` then copies three rows.
    - Nodes are grouped by level (depth), the unit of parallelism: per level, a step does
      one gather of every term of every slot, one multiply, one add per rank (term r of
      every node at once: the sequential sum, elementwise across slots and nodes), the
      bias/response, the activations, and one scatter into the value matrix.
    - Padding is exact: an unused term is weight 0.0 times the 0.0 column, and adding +0.0
      to a sum that started at +0.0 changes no bit (such a sum is never -0.0). Unused node
      positions write to the scratch column. Aggregations other than sum are computed with
      masks over the real terms, in the order the scalar code uses.
    - Capacities grow, with headroom, when a network does not fit, re-packing the loaded
      slots once; the levels and ranks a step processes follow the networks loaded now.

    `overflow[k]` turns True when a reference activation raised OverflowError in slot k
    (`square`/`cube` of a huge value, where the scalar code raises too); that slot's outputs
    are then NaN.
    """

    _ZERO, _TRASH = 0, 1  # constant columns, right after the inputs

    def __init__(self, slots: int, num_inputs: int, num_outputs: int):
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.slots, self.num_inputs, self.num_outputs = slots, num_inputs, num_outputs
        self._loaded: list[CompiledNetwork | None] = [None] * slots
        self.overflow = np.zeros(slots, bool)
        self._allocate(_Layout(np.array([num_outputs]), np.array([[num_outputs]]), 8,
                               num_inputs, num_outputs))

    def _allocate(self, lay: _Layout) -> None:
        K, nin = self.slots, self.num_inputs
        self._lay = lay
        C = nin + 2 + lay.columns
        self._values = np.zeros((K, C))
        self._flat = self._values.reshape(-1)
        self._base = np.arange(K, dtype=np.intp) * C
        T, N = lay.terms, lay.total_nodes
        self._idx = lay.idx_tmpl + self._base[:, None]
        self._f = np.zeros((K, lay.f_size))
        self._code = np.zeros((K, lay.code_size), np.intp)
        self._loads = 0
        self._views = []
        for t0, ranks, n0, J in lay.levels:
            t1 = t0 + sum(w for _, w in ranks)
            self._views.append((
                self._idx[:, t0:t1], self._f[:, t0:t1], ranks, self._idx[:, T + n0:T + n0 + J],
                self._f[:, T + n0:T + n0 + J], self._f[:, T + N + n0:T + N + n0 + J],
                self._code[:, n0:n0 + J], self._code[:, N + n0:N + n0 + J],
                self._code[:, 2 * N + n0:2 * N + n0 + J]))
        self._plan = None

    # ------------------------------------------------------------------ loading
    def preload(self, nets: Sequence[CompiledNetwork]) -> None:
        """Pack `nets` for this batch in one go, so that loading each later is cheap."""
        key = self._lay.key
        todo = list({id(n): n for n in nets if n._rows is None or n._rows[0] != key}.values())
        if not todo:
            return
        for net in todo:
            if net.num_inputs != self.num_inputs or net.num_outputs != self.num_outputs:
                raise GenomeError(f"network {net.key}: {net.num_inputs} inputs and "
                                  f"{net.num_outputs} outputs, the batch has "
                                  f"{self.num_inputs} and {self.num_outputs}")
        packed = _Packed(todo, self.num_inputs)
        if not self._lay.fits(packed):
            self._allocate(self._lay.grown(packed, self.num_inputs, self.num_outputs))
            loaded = [(k, n) for k, n in enumerate(self._loaded) if n is not None]
            self.preload(todo + [n for _, n in loaded])
            for k, net in loaded:
                self._write(k, net)
            return
        idx, f, code = self._lay.rows(packed)
        for i, net in enumerate(todo):
            net._rows = (self._lay.key, idx[i], f[i], code[i], packed.needs[i])

    def set(self, slot: int, net: CompiledNetwork | None) -> None:
        """Load `net` into `slot`; None empties it (its outputs read 0.0)."""
        self.overflow[slot] = False
        self._loaded[slot] = net
        if net is None:
            np.add(self._lay.idx_tmpl, self._base[slot], out=self._idx[slot])
            self._f[slot] = 0.0
            self._code[slot] = 0
            return
        if net._rows is None or net._rows[0] != self._lay.key:
            self.preload([net])
        self._write(slot, net)
        self._loads += 1
        if self._plan is not None and not self._plan_fits(net._rows[4]):
            self._plan = None

    def _plan_fits(self, needs: tuple[int, tuple[int, ...]]) -> bool:
        """Can the current plan evaluate a network with these needs exactly? It can if it
        covers its levels and ranks and applies its one activation to whole levels. A plan
        wider or deeper than the networks need costs some work but is still exact (zero
        terms, scratch writes), so it is kept until `slots` loads have passed, then rebuilt
        to follow what is loaded."""
        act, ranks = needs
        plan_act, plan_ranks = self._plan_shape
        return (act >= 1 and self._loads < self.slots and len(ranks) <= len(plan_ranks) and
                all(r <= p for r, p in zip(ranks, plan_ranks)) and
                all(a == act for a in plan_act[:len(ranks)]))

    def _write(self, slot: int, net: CompiledNetwork) -> None:
        _, idx, f, code, _ = net._rows
        np.add(idx, self._base[slot], out=self._idx[slot])
        self._f[slot] = f
        self._code[slot] = code

    def _make_plan(self) -> list:
        """What a step does at each level given the networks loaded now. Built lazily, so
        that several loads between two steps cost one rebuild, and kept while the networks
        loaded since fit it (see _plan_fits). `_plan_shape` records, per level, the one
        activation code applied to the whole level (1: identity, nothing applied; -1:
        several, or other aggregations than sum) and the ranks covered."""
        plan, plan_act, plan_ranks = [], [], []
        self._loads = 0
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
            plan_ranks.append(R)
            plan_act.append(-1 if aggs is not None or any(w is not None for _, w in acts) or
                            (acts and counts[1]) else _ACT_CODE[acts[0][0]] if acts else 1)
        self._plan_shape = (plan_act, plan_ranks)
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
        return flat.take(self._idx[:, len(self._lay.idx_tmpl) - self.num_outputs:])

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
