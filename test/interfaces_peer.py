"""The other process of test_interfaces.py: a minimal rclpy node speaking eneat_interfaces.

    python interfaces_peer.py simulator   answers each EvaluationRequest on `evaluation_requests`
                                          with an EvaluationResult on `evaluation_results`, and
                                          sends the request back unchanged on `request_echo`
    python interfaces_peer.py latch N     publishes PopulationStats for generations 1..N on
                                          `population_stats`, latched (TRANSIENT_LOCAL, depth 1),
                                          before anyone subscribes, then keeps the node alive

It prints READY when its endpoints exist and PUBLISHED when done, for the test to wait on, and
exits cleanly on SIGINT.
"""
import sys
import time

import rclpy
from eneat_ros.nodes.common import LATCHED_QOS, WORK_QOS, NodeExit, run

from eneat_interfaces.msg import EvaluationRequest, EvaluationResult, GenomeEvaluation
from eneat_interfaces.msg import PopulationStats



def wait_matched(publisher, timeout=20.0):
    """Before a volatile publish: wait until the subscriber is matched from this side too."""
    deadline = time.monotonic() + timeout
    while publisher.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            raise RuntimeError(f"no subscriber on {publisher.topic_name}")
        time.sleep(0.01)


def simulator(node):
    results = node.create_publisher(EvaluationResult, "evaluation_results", WORK_QOS)
    echo = node.create_publisher(EvaluationRequest, "request_echo", WORK_QOS)

    def on_request(req):
        out = EvaluationResult(run_id=req.run_id, request_id=req.request_id,
                               simulator_id="peer")
        out.header.stamp = node.get_clock().now().to_msg()
        for genome, seed in zip(req.genomes, req.episode_seeds):
            out.evaluations.append(GenomeEvaluation(
                genome_key=genome.key,
                fitness=float(sum(genome.conn_weight)),
                gym_return=float(seed),
                distance=float(len(genome.node_ids)),
                steps=len(genome.conn_innovation),
                behaviour=list(genome.node_bias),
                error=""))
        wait_matched(echo)
        wait_matched(results)
        echo.publish(req)
        results.publish(out)
        print(f"PUBLISHED request {req.request_id}", flush=True)

    node.create_subscription(EvaluationRequest, "evaluation_requests", on_request, WORK_QOS)
    print("READY", flush=True)


def latch(node, generations):
    stats = node.create_publisher(PopulationStats, "population_stats", LATCHED_QOS)
    print("READY", flush=True)
    for gen in range(1, generations + 1):
        msg = PopulationStats(run_id="peer-run", strategy="eneat", generation=gen,
                              evaluations=100 * gen, best_fitness=10.0 * gen,
                              mean_fitness=float(gen), std_fitness=0.5,
                              diversity=float("nan"), species_count=2,
                              species_ids=[1, 2], species_sizes=[60, 40],
                              species_best=[10.0 * gen, 5.0], champion_key=1000 + gen,
                              champion_fitness=10.0 * gen, evaluations_per_second=123.5,
                              elapsed_s=1.5 * gen, ignored_results=gen - 1)
        msg.header.stamp = node.get_clock().now().to_msg()
        stats.publish(msg)
    print(f"PUBLISHED {generations}", flush=True)


def make_node(argv):
    node = rclpy.create_node("interfaces_peer")
    if argv[1] == "simulator":
        simulator(node)
    elif argv[1] == "latch":
        latch(node, int(argv[2]))
    else:
        raise NodeExit(2, f"unknown mode {argv[1]!r}")
    return node


if __name__ == "__main__":
    # The package's own node runner: executor made before READY, clean exit on SIGINT/SIGTERM.
    run(lambda: make_node(sys.argv), "interfaces_peer")
