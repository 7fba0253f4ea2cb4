"""eneat_interfaces over real DDS between two processes (isolated: see ros_helpers.py)."""
import math
import sys

import pytest

from eneat_interfaces.msg import (EpisodeSettings, EvaluationRequest, EvaluationResult, Genome,
                                  PopulationStats)
from eneat_ros.neat.genome import ConnectionGene, NodeGene
from eneat_ros.neat.genome import Genome as GenomeData
from eneat_ros.nodes.common import LATCHED_QOS, WORK_QOS

from ros_helpers import TEST_DIR, to_plain

PEER = str(TEST_DIR / "interfaces_peer.py")

# Genome.msg field -> (section, column) of Genome.to_dict()
GENOME_FIELDS = {
    "key": (None, "key"), "num_inputs": (None, "num_inputs"),
    "num_outputs": (None, "num_outputs"),
    "node_ids": ("nodes", "id"), "node_bias": ("nodes", "bias"),
    "node_response": ("nodes", "response"), "node_activation": ("nodes", "activation"),
    "node_aggregation": ("nodes", "aggregation"),
    "conn_innovation": ("connections", "innovation"), "conn_in": ("connections", "in"),
    "conn_out": ("connections", "out"), "conn_weight": ("connections", "weight"),
    "conn_enabled": ("connections", "enabled"),
}


def sample_genome(key: int, fitness=None) -> GenomeData:
    """A small valid genome: 17 inputs, 6 outputs, one hidden node, a disabled connection."""
    nodes = {i: NodeGene(i, 0.1 * i - 0.25, 1.0, "tanh", "sum") for i in range(6)}
    nodes[6] = NodeGene(6, -1.5e-3, 0.75, "clamped", "sum")
    conns = {
        1: ConnectionGene(1, -1, 0, 0.5, True),
        2: ConnectionGene(2, -17, 6, -2.25, True),
        3: ConnectionGene(3, 6, 5, 1e-9, True),
        7: ConnectionGene(7, -3, 5, 3.0, False),
    }
    return GenomeData(key, 17, 6, nodes, conns, fitness)


def genome_to_msg(genome: GenomeData) -> Genome:
    data = genome.to_dict()
    msg = Genome(fitness=math.nan if genome.fitness is None else genome.fitness)
    for field, (section, column) in GENOME_FIELDS.items():
        setattr(msg, field, data[column] if section is None else data[section][column])
    return msg


def test_genome_msg_mirrors_to_dict():
    """Genome.msg has one field for each entry of Genome.to_dict(), plus fitness, and a
    genome survives the trip to a message and back (through serialisation) unchanged."""
    from rclpy.serialization import deserialize_message, serialize_message

    data = sample_genome(42).to_dict()
    dict_columns = {(None, k) for k, v in data.items() if not isinstance(v, dict)}
    dict_columns |= {(s, c) for s, cols in data.items() if isinstance(cols, dict) for c in cols}
    assert set(GENOME_FIELDS.values()) == dict_columns
    assert set(Genome.get_fields_and_field_types()) == set(GENOME_FIELDS) | {"fitness"}

    msg = deserialize_message(serialize_message(genome_to_msg(sample_genome(42))), Genome)
    back = {"key": msg.key, "num_inputs": msg.num_inputs, "num_outputs": msg.num_outputs,
            "nodes": {}, "connections": {}}
    for field, (section, column) in GENOME_FIELDS.items():
        if section is not None:
            back[section][column] = list(getattr(msg, field))
    assert GenomeData.from_dict(back) == sample_genome(42)
    assert math.isnan(msg.fitness)


def make_request() -> EvaluationRequest:
    episode = EpisodeSettings(env_id="Walker2d-v5", max_steps=1000, frame_skip=4,
                              terminate_when_unhealthy=True, reset_noise_scale=5e-3,
                              reward="independent_leg",
                              reward_param_names=["forward_weight", "ctrl_cost_weight"],
                              reward_param_values=[1.25, 1e-3])
    req = EvaluationRequest(run_id="run-7f3a", generation=3, request_id=2**40 + 5,
                            simulator_id="peer", episode=episode,
                            genomes=[genome_to_msg(sample_genome(11)),
                                     genome_to_msg(sample_genome(12, fitness=-3.5))],
                            episode_seeds=[2**63 + 1, 7], deadline_s=30.0)
    req.header.stamp.sec = 1_700_000_000
    req.header.frame_id = "eneat"
    return req


def test_evaluation_request_round_trip(ros, children):
    """The evolver side (this process) sends an EvaluationRequest with genomes to a simulator
    (a child process); the request comes back bit for bit, and the result matches it."""
    peer = children.python(PEER, "simulator")
    peer.wait_for_line("READY")

    results, echoes = [], []
    pub = ros.node.create_publisher(EvaluationRequest, "evaluation_requests", WORK_QOS)
    res_sub = ros.node.create_subscription(EvaluationResult, "evaluation_results",
                                           results.append, WORK_QOS)
    echo_sub = ros.node.create_subscription(EvaluationRequest, "request_echo",
                                            echoes.append, WORK_QOS)
    ros.wait_for_subscribers(pub)
    ros.wait_for_publishers(res_sub)
    ros.wait_for_publishers(echo_sub)

    sent = make_request()
    pub.publish(sent)
    ros.spin_until(lambda: results and echoes, what="the result and the echoed request")

    assert to_plain(echoes[0]) == to_plain(sent)
    result = results[0]
    assert (result.run_id, result.request_id, result.simulator_id) == (
        "run-7f3a", 2**40 + 5, "peer")
    assert [e.genome_key for e in result.evaluations] == [11, 12]
    first = result.evaluations[0]
    genome = sample_genome(11)
    assert first.fitness == sum(c.weight for c in genome.sorted_connections())
    assert first.gym_return == float(2**63 + 1)
    assert first.steps == 4 and first.distance == 7.0 and first.error == ""
    assert list(first.behaviour) == [genome.nodes[k].bias for k in sorted(genome.nodes)]
    assert peer.proc.poll() is None, "the peer died:\n" + peer.output()


def test_population_stats_latched_for_late_subscriber(ros, children):
    """PopulationStats published TRANSIENT_LOCAL with depth 1 before anyone listens reaches a
    subscriber that joins later and asks for TRANSIENT_LOCAL: the latest generation only."""
    peer = children.python(PEER, "latch", "3")
    peer.wait_for_line("PUBLISHED 3")

    received = []
    sub = ros.node.create_subscription(PopulationStats, "population_stats", received.append,
                                       LATCHED_QOS)
    ros.wait_for_publishers(sub)
    ros.spin_until(lambda: received, what="the latched PopulationStats")

    stats = received[0]
    assert stats.generation == 3, "depth 1: only the latest generation is kept"
    assert (stats.run_id, stats.strategy, stats.evaluations) == ("peer-run", "eneat", 300)
    assert list(stats.species_ids) == [1, 2] and list(stats.species_sizes) == [60, 40]
    assert list(stats.species_best) == [30.0, 5.0]
    assert math.isnan(stats.diversity)
    assert (stats.champion_key, stats.ignored_results) == (1003, 2)
    assert stats.header.stamp.sec > 0


def test_children_are_stopped_cleanly(children):
    """The helpers' contract that other tests rely on: a ROS child exits on SIGINT (rclpy's
    clean shutdown), and stop() reports its exit code."""
    peer = children.python(PEER, "simulator")
    peer.wait_for_line("READY")
    code = peer.stop()
    assert code == 0, peer.output()


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
