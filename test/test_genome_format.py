"""The genome data format: round trip, and clear errors for anything malformed."""
import json
import math

import pytest

from eneat_ros.neat.genome import Genome, GenomeError, creates_cycle, find_cycle
from genome_factory import make_genome


def test_round_trip_through_json_is_exact():
    g = make_genome(7, [(0, -1, 0, 0.1 + 0.2), (1, -2, 0, -1e-300, False), (5, -1, 2, 3.5),
                        (6, 2, 0, 1 / 3)], hidden=[2])
    back = Genome.from_dict(json.loads(json.dumps(g.to_dict())))
    assert back == g
    assert back.connections[0].weight == 0.1 + 0.2
    assert back.connections[6].weight == 1 / 3
    assert back.connections[1].enabled is False


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("key"), "genome.key: missing"),
    (lambda d: d["nodes"]["bias"].pop(), "different lengths"),
    (lambda d: d["nodes"]["activation"].__setitem__(0, "swish"), "unknown 'swish'"),
    (lambda d: d["nodes"]["aggregation"].__setitem__(0, "median"), "unknown 'median'"),
    (lambda d: d["connections"]["weight"].__setitem__(0, math.inf), "not finite"),
    (lambda d: d["connections"]["weight"].__setitem__(0, "1.0"), "expected a number"),
    (lambda d: d["connections"]["in"].__setitem__(0, -9), "unknown node -9"),
    (lambda d: d["connections"]["out"].__setitem__(0, -1), "into inputs"),
    (lambda d: d["connections"]["innovation"].__setitem__(1, 0), "duplicate innovation"),
    (lambda d: d["connections"]["enabled"].__setitem__(0, 1), "expected a bool"),
    (lambda d: d["nodes"]["id"].__setitem__(0, 5), "output node(s) [0] missing"),
    (lambda d: d.__setitem__("connections", []), "not an object of columns"),
])
def test_malformed_genome_names_the_problem(mutate, message):
    d = make_genome(1, [(0, -1, 0, 0.5), (1, -2, 0, 0.5)]).to_dict()
    mutate(d)
    with pytest.raises(GenomeError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):
        Genome.from_dict(d)


def test_cycle_is_rejected_with_its_path():
    g = make_genome(1, [(0, -1, 1, 1.0), (1, 1, 2, 1.0), (2, 2, 1, 1.0, False), (3, 2, 0, 1.0)],
                    hidden=[1, 2])
    assert find_cycle(g) in ([1, 2, 1], [2, 1, 2])
    with pytest.raises(GenomeError, match="cycle"):
        Genome.from_dict(g.to_dict())


def test_creates_cycle():
    g = make_genome(1, [(0, -1, 1, 1.0), (1, 1, 2, 1.0), (2, 2, 0, 1.0)], hidden=[1, 2])
    assert creates_cycle(g, 2, 1)
    assert creates_cycle(g, 0, 1)
    assert creates_cycle(g, 1, 1)
    assert not creates_cycle(g, 1, 0)
    assert not creates_cycle(g, -2, 2)
