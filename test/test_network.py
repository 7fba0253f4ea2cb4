"""The network semantics (hand-computed cases, pruning, compile errors) and the batched
evaluator's bit-identity with the reference."""
import math
import re

import numpy as np
import pytest

from eneat_ros.neat.activations import ACTIVATIONS
from eneat_ros.neat.genome import ConnectionGene, Genome, GenomeError, NodeGene
from eneat_ros.neat.batched import BatchedNetworks
from eneat_ros.neat.network import FeedForwardNetwork, compile_genome
from genomes import evolved_genome, initial_genome, random_genome


def make(num_inputs, nodes, conns, num_outputs=1):
    """nodes: (id, bias, response, activation[, aggregation]); conns: (innovation, src, dst,
    weight[, enabled])."""
    return Genome(0, num_inputs, num_outputs,
                  {n[0]: NodeGene(n[0], n[1], n[2], n[3], n[4] if len(n) > 4 else "sum")
                   for n in nodes},
                  {c[0]: ConnectionGene(c[0], c[1], c[2], c[3], c[4] if len(c) > 4 else True)
                   for c in conns})


def bits(x):
    """The float64 bits, every NaN as one: which NaN an operation with two NaN operands
    returns is the compiler's choice (it may swap the operands of +), and a NaN's sign
    reaches no number (abs, relu, clamped and comparisons ignore it)."""
    x = np.array(x, dtype=np.float64, ndmin=1)
    x[np.isnan(x)] = math.nan
    return x.view(np.uint64)


# ---------------------------------------------------------------------------- semantics
def test_one_hidden_node_and_a_disabled_connection():
    g = make(2, [(0, 0.1, 1.0, "clamped"), (1, -0.2, 0.5, "identity")],
             [(1, -1, 1, 0.5), (2, -2, 1, -1.0), (3, 1, 0, 2.0), (4, -1, 0, 100.0, False)])
    x1, x2 = 0.3, 0.4
    hidden = -0.2 + 0.5 * (0.5 * x1 + -1.0 * x2)
    assert FeedForwardNetwork.create(g).activate([x1, x2]) == [
        max(-1.0, min(1.0, 0.1 + 1.0 * (2.0 * hidden)))]


def test_unconnected_output_is_activation_of_bias():
    g = make(3, [(0, 0.3, 2.0, "sigmoid"), (1, -0.7, 1.0, "tanh", "product")],
             [(1, -1, 0, 5.0, False)], num_outputs=2)
    out = FeedForwardNetwork.create(g).activate([1.0, 2.0, 3.0])
    assert out == [ACTIVATIONS["sigmoid"](0.3), ACTIVATIONS["tanh"](-0.7 + 1.0 * 1.0)]


def test_terms_are_summed_sequentially_in_innovation_order():
    # (1e16 + 1) - 1e16 is 0 in float64, (1e16 - 1e16) + 1 is 1: the order shows.
    g = make(3, [(0, 0.0, 1.0, "identity")],
             [(7, -1, 0, 1.0), (2, -2, 0, 1.0), (5, -3, 0, -1.0)])
    net = FeedForwardNetwork.create(g)
    assert net.activate([1.0, 1e16, 1e16]) == [1.0]   # innovation order: -2, -3, -1
    g.connections[1] = g.connections.pop(7)
    g.connections[1].innovation = 1
    assert FeedForwardNetwork.create(g).activate([1.0, 1e16, 1e16]) == [0.0]  # -1, -2, -3


def test_other_aggregations():
    conns = [(1, -1, 0, 1.0), (2, -2, 0, 2.0), (3, -3, 0, -1.0)]
    x = [3.0, -1.0, 0.5]
    terms = [3.0, -2.0, -0.5]
    for agg, expected in [("sum", 0.5), ("product", 3.0), ("max", 3.0), ("min", -2.0),
                          ("mean", 0.5 / 3)]:
        g = make(3, [(0, 0.0, 1.0, "identity", agg)], conns)
        assert FeedForwardNetwork.create(g).activate(x) == [expected], agg
    assert terms  # the terms the expectations were worked out from


def test_pruning_keeps_only_what_feeds_an_output():
    g = make(2, [(0, 0.0, 1.0, "identity"), (1, 0.0, 1.0, "identity"),
                 (2, 0.0, 1.0, "identity"), (3, 0.0, 1.0, "identity"),
                 (4, 0.0, 1.0, "identity")],
             [(1, -1, 1, 1.0), (2, 1, 0, 1.0),        # 1 feeds the output
              (3, -1, 2, 1.0),                        # 2 feeds nothing
              (4, -2, 3, 1.0), (5, 3, 0, 1.0, False),  # 3's only way out is disabled
              (6, -1, 4, 1.0), (7, 4, 2, 1.0)])       # 4 feeds only the pruned 2
    net = compile_genome(g)
    assert net.node_ids == (1, 0)


def test_a_cycle_through_a_disabled_connection_compiles():
    g = make(1, [(0, 0.0, 1.0, "identity"), (1, 0.0, 1.0, "identity")],
             [(1, -1, 1, 1.0), (2, 1, 0, 1.0), (3, 0, 1, 1.0, False)])
    assert FeedForwardNetwork.create(g).activate([2.0]) == [2.0]


@pytest.mark.parametrize("edit, message", [
    (lambda g: g.connections.update({9: ConnectionGene(9, 0, 1, 1.0, True)}), "cycle"),
    (lambda g: g.connections.update({9: ConnectionGene(9, 5, 6, 1.0, True),
                                     10: ConnectionGene(10, 6, 5, 1.0, True)}), "cycle"),
    (lambda g: g.connections.update({9: ConnectionGene(9, -4, 0, 1.0, True)}),
     "unknown node -4"),
    (lambda g: g.connections.update({9: ConnectionGene(9, -1, 42, 1.0, True)}),
     "unknown or input node 42"),
    (lambda g: g.connections.update({9: ConnectionGene(9, -1, -2, 1.0, True)}),
     "unknown or input node -2"),
    (lambda g: setattr(g.connections[2], "weight", math.nan), "non-finite weight"),
    (lambda g: setattr(g.connections[3], "weight", math.inf), "non-finite weight"),
    (lambda g: setattr(g.nodes[1], "bias", math.inf), "non-finite bias"),
    (lambda g: setattr(g.nodes[0], "response", math.nan), "non-finite bias or response"),
    (lambda g: setattr(g.nodes[0], "activation", "swish"), "unknown activation"),
    (lambda g: g.nodes.pop(0), "output node(s) [0] missing"),
    (lambda g: g.nodes.update({-3: NodeGene(-3, 0.0, 1.0, "identity", "sum")}), "input id"),
])
def test_compile_errors(edit, message):
    g = make(3, [(0, 0.0, 1.0, "identity"), (1, 0.0, 1.0, "identity"),
                 (5, 0.0, 1.0, "identity"), (6, 0.0, 1.0, "identity")],
             [(1, -1, 1, 1.0), (2, 1, 0, 1.0), (3, -2, 0, 1.0, False)])
    compile_genome(g)
    edit(g)
    with pytest.raises(GenomeError, match=re.escape(message)):
        compile_genome(g)


def test_wrong_shape_is_an_error():
    g = initial_genome(np.random.default_rng(0))
    compile_genome(g, 17, 6)
    with pytest.raises(GenomeError, match="has 17 inputs, expected 16"):
        compile_genome(g, 16, 6)
    with pytest.raises(GenomeError, match="has 6 outputs, expected 7"):
        FeedForwardNetwork.create(g, 17, 7)
    with pytest.raises(GenomeError, match="inputs and 6 outputs, the batch has 16"):
        BatchedNetworks(4, 16, 6).set(0, compile_genome(g))


# ---------------------------------------------------------------------------- batched
def random_inputs(rng, k, n):
    x = rng.normal(size=(k, n)) * rng.choice([1e-3, 1.0, 10.0, 1e3, 1e150, 1e300], size=(k, 1))
    special = rng.random((k, n))
    x[special < 0.03] = 0.0
    x[(special >= 0.03) & (special < 0.04)] = -0.0
    x[(special >= 0.04) & (special < 0.045)] = math.inf
    x[(special >= 0.045) & (special < 0.05)] = math.nan
    return x


def reference_outputs(net, x):
    try:
        return np.array(net.activate(x.tolist())), False
    except OverflowError:   # square/cube of a huge value raise in the scalar code
        return None, True


def check_bit_identical(rng, genomes, slots, steps, refills_per_step):
    batch = BatchedNetworks(slots, genomes[0].num_inputs, genomes[0].num_outputs)
    refs = [None] * slots
    failed = [False] * slots   # an overflow ends a slot's episode: its outputs stay NaN
    pool = iter(genomes)
    for k in range(slots):
        net = compile_genome(next(pool))
        batch.set(k, net)
        refs[k] = FeedForwardNetwork(net)
    compared = 0
    for _ in range(steps):
        x = random_inputs(rng, slots, genomes[0].num_inputs)
        y = batch.activate(x)
        for k in range(slots):
            if failed[k]:
                continue
            want, overflow = reference_outputs(refs[k], x[k])
            assert batch.overflow[k] == overflow
            failed[k] = overflow
            if not overflow:
                assert (bits(y[k]) == bits(want)).all(), (k, want, y[k])
                compared += 1
        for k in rng.choice(slots, refills_per_step, replace=False):
            g = next(pool, None)
            if g is None:
                return compared
            net = compile_genome(g)
            batch.set(int(k), net)
            refs[k] = FeedForwardNetwork(net)
            failed[k] = False
    return compared


def test_batched_is_bit_identical_on_random_genomes():
    rng = np.random.default_rng(1)
    genomes = [random_genome(rng, k) for k in range(400)]
    assert check_bit_identical(rng, genomes, slots=48, steps=40, refills_per_step=9) > 1000


def test_batched_is_bit_identical_with_deep_wide_and_sum_only_genomes():
    rng = np.random.default_rng(2)
    genomes = [random_genome(rng, k, hidden=int(rng.integers(0, 25)),
                             connections=int(rng.integers(0, 160)),
                             activations=("clamped", "sigmoid", "identity"),
                             aggregations=("sum",), weight_scale=3.0)
               for k in range(150)]
    genomes += [initial_genome(rng, k) for k in range(150, 250)]
    rng.shuffle(genomes)
    assert check_bit_identical(rng, genomes, slots=32, steps=40, refills_per_step=6) > 800


def test_batched_is_bit_identical_on_runs_of_genome_families():
    """Single-activation genomes of several families and depths, mixed and then in runs of
    one family, as a population of several species arrives."""
    rng = np.random.default_rng(6)
    genomes = []
    for k in range(300):
        kind = k % 6
        if kind < 2:
            genomes.append(initial_genome(rng, k, fraction=rng.uniform(0.1, 0.9)))
        elif kind == 2:
            genomes.append(initial_genome(rng, k, activation="sigmoid"))
        elif kind == 3:
            genomes.append(evolved_genome(rng, k, splits=int(rng.integers(1, 8))))
        elif kind == 4:
            genomes.append(initial_genome(rng, k, activation="identity"))
        else:
            genomes.append(random_genome(rng, k, activations=("clamped",), aggregations=("sum",)))
    order = rng.permutation(len(genomes))
    genomes = [genomes[i] for i in order[:150]] + sorted(
        (genomes[i] for i in order[150:]), key=lambda g: g.key % 6)   # runs of one family
    assert check_bit_identical(rng, genomes, slots=12, steps=60, refills_per_step=3) > 500


def test_single_slot_and_empty_slots():
    rng = np.random.default_rng(3)
    g = random_genome(rng, 0, hidden=5)
    batch = BatchedNetworks(3, 17, 6)
    batch.set(1, compile_genome(g))
    x = random_inputs(rng, 3, 17)
    y = batch.activate(x)
    assert (y[[0, 2]] == 0.0).all()
    assert (bits(y[1]) == bits(FeedForwardNetwork.create(g).activate(x[1].tolist()))).all()
    batch.set(1, None)
    assert (batch.activate(x) == 0.0).all()


def test_overflow_is_reported_per_slot():
    g = make(1, [(0, 0.0, 1.0, "cube")], [(1, -1, 0, 1.0)])
    ok = make(1, [(0, 0.0, 1.0, "cube")], [(1, -1, 0, 1e-3)])
    batch = BatchedNetworks(2, 1, 1)
    batch.set(0, compile_genome(g))
    batch.set(1, compile_genome(ok))
    y = batch.activate(np.array([[1e200], [1e10]]))
    assert batch.overflow.tolist() == [True, False]
    assert math.isnan(y[0, 0]) and y[1, 0] == (1e-3 * 1e10) ** 3
    with pytest.raises(OverflowError):
        FeedForwardNetwork.create(g).activate([1e200])


@pytest.mark.parametrize("name", sorted(ACTIVATIONS))
def test_every_activation_is_bit_identical_on_special_values(name):
    """Each activation as the batched evaluator computes it, against the reference, at the
    clipping bounds, signed zeros, infinities, NaN and random values. The second genome's
    pre-activation is -0.0 + -1 * (0.0 + -x): x itself, -0.0 included."""
    rng = np.random.default_rng(4)
    z = np.concatenate([[0.0, -0.0, math.inf, -math.inf, math.nan, 1.0, -1.0, 12.0, -12.0,
                         24.0, -24.0, 3.4, -3.4, 1e-300, 5e-324, 1e154, -1e154, 1e300],
                        np.nextafter(12.0, [0.0, 24.0]), np.nextafter(-24.0, [0.0, -48.0]),
                        rng.normal(size=300), rng.normal(size=300) * 30.0])
    for bias, response, weight in ((0.0, 1.0, 1.0), (-0.0, -1.0, -1.0)):
        net = compile_genome(make(1, [(0, bias, response, name)], [(1, -1, 0, weight)]))
        ref = FeedForwardNetwork(net)
        batch = BatchedNetworks(len(z), 1, 1)
        for k in range(len(z)):
            batch.set(k, net)
        got = batch.activate(z[:, None])[:, 0]
        for k, v in enumerate(z.tolist()):
            want, overflow = reference_outputs(ref, np.array([v]))
            assert batch.overflow[k] == overflow
            if not overflow:
                assert bits(got[k]) == bits(want[0]), (name, v, got[k], want)


def test_growth_while_slots_are_loaded():
    rng = np.random.default_rng(5)
    small = [compile_genome(initial_genome(rng, k)) for k in range(12)]
    big = [compile_genome(random_genome(rng, k, hidden=20, connections=150,
                                        activations=("clamped", "tanh")))
           for k in range(12, 20)]
    batch = BatchedNetworks(8, 17, 6)
    for k in range(8):
        batch.set(k, small[k])
    x = random_inputs(rng, 8, 17)
    loaded = list(small[:8])

    def check():
        y = batch.activate(x)
        for k, net in enumerate(loaded):
            assert (bits(y[k]) == bits(FeedForwardNetwork(net).activate(x[k].tolist()))).all()

    check()
    for k in (1, 4, 6):           # each larger than the rows so far: they grow under the rest
        batch.set(k, big[k])
        loaded[k] = big[k]
        check()
    batch.set(2, small[11])
    loaded[2] = small[11]
    check()
    with pytest.raises(ValueError, match=r"inputs of shape \(8, 16\), expected \(8, 17\)"):
        batch.activate(x[:, :16])
