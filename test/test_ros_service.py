"""The ROS service over real DDS between real processes: evolver, simulators, and what goes
wrong (killed simulators, a killed evolver, malformed and foreign messages).

Every run here uses one small configuration, and its bit-for-bit reference is `eneat train`
on the same configuration and seed.
"""
import signal

import pytest
from eneat_interfaces.msg import EvaluationRequest, EvaluationResult, PopulationStats

from eneat_ros import messages
from eneat_ros.neat.evaluation import Evaluation
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from eneat_ros.nodes.common import POPULATION_STATS, REQUESTS, RESULTS, WORK_QOS
from eneat_ros.run_config import RunConfig
from eneat_ros.run_dir import RunDirectory, deterministic_stats
from eneat_ros.training import train
from ros_helpers import ROOT

GENERATIONS = 4
SMALL = {"population_size": 20, "max_steps": 200, "max_generations": GENERATIONS, "seed": 3}


def small_params(run_dir, **extra):
    params = {"config_file": str(ROOT / "config" / "nc_eneat.yaml"), "run_dir": str(run_dir),
              **SMALL, **extra}
    return [a for k, v in params.items() for a in ("-p", f"{k}:={_ros(v)}")]


def _ros(v):
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def evolver(children, run_dir, **extra):
    return children.python("-m", "eneat_ros.nodes.evolver", "--ros-args",
                           *small_params(run_dir, **extra), name="evolver")


def simulator(children, name, slots=8):
    return children.python("-m", "eneat_ros.nodes.simulator", "--ros-args", "-p",
                           f"slots:={slots}", "-p", "threads:=1", "-p", f"simulator_id:={name}",
                           name=name)


def wait_exit(child, timeout=240):
    child.proc.wait(timeout=timeout)
    return child.proc.returncode


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """`eneat train` on the same configuration: what every ROS run must equal bit for bit."""
    path = tmp_path_factory.mktemp("reference")
    config = RunConfig.from_file(ROOT / "config" / "nc_eneat.yaml", **SMALL)
    train(config, RunDirectory(path), slots=8, threads=1)
    return RunDirectory(path)


def same_run(a: RunDirectory, b: RunDirectory):
    assert deterministic_stats(a.read_stats()) == deterministic_stats(b.read_stats())
    ca, cb = a.champion().to_dict(), b.champion().to_dict()
    ca["run"].pop("run_id"), cb["run"].pop("run_id")
    assert ca == cb


@pytest.mark.parametrize("n_simulators", [1, 3])
def test_ros_run_equals_local_training(tmp_path, children, ros, reference, n_simulators):
    got = []
    # Deeper than the publisher's latched depth 1, so no generation's message is dropped.
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sub = ros.node.create_subscription(PopulationStats, POPULATION_STATS, got.append, qos)
    ev = evolver(children, tmp_path)
    # No generation can end before a simulator exists: match first, then start them.
    ros.wait_for_publishers(sub, timeout=60)
    for i in range(n_simulators):
        simulator(children, f"sim{i}")
    ros.spin_until(lambda: ev.proc.poll() is not None, timeout=240, what="the evolver to end")
    assert ev.proc.returncode == 0
    assert "run complete" in ev.output()
    same_run(RunDirectory(tmp_path), reference)
    ros.spin_until(lambda: len(got) >= GENERATIONS, timeout=60,
                   what="stats of every generation")
    assert [m.generation for m in got] == list(range(GENERATIONS))
    assert got[-1].evaluations == 20 * GENERATIONS and got[-1].species_count > 0
    assert got[-1].species_count == len(got[-1].species_sizes) and sum(got[-1].species_sizes) == 20


def test_killed_simulator_and_late_simulator(tmp_path, children, reference):
    victim = simulator(children, "victim", slots=4)
    ev = evolver(children, tmp_path, heartbeat_timeout_s=2.0)
    ev.wait_for_line("generation 0:", timeout=120)
    victim.proc.send_signal(signal.SIGKILL)          # mid-run, with work outstanding
    simulator(children, "late")
    assert wait_exit(ev) == 0
    assert "victim went silent" in ev.output() and "simulator late joined" in ev.output()
    same_run(RunDirectory(tmp_path), reference)


def test_evolver_waits_for_min_simulators(tmp_path, children, reference):
    """With min_simulators 2 no work goes out while one simulator is known; the second one
    starts the run; after min_simulators_timeout_s the evolver starts with fewer."""
    first = simulator(children, "first")
    ev = evolver(children, tmp_path, min_simulators=2)
    ev.wait_for_line("simulator first joined", timeout=60)
    with pytest.raises(AssertionError, match="timed out"):
        ev.wait_for_line("generation 0:", timeout=4)
    simulator(children, "second")
    assert wait_exit(ev) == 0
    assert ev.output().index("simulator second joined") < ev.output().index("generation 0:")
    same_run(RunDirectory(tmp_path), reference)
    first.proc.send_signal(signal.SIGTERM)
    alone = evolver(children, tmp_path / "alone", min_simulators=3, min_simulators_timeout_s=2.0)
    assert wait_exit(alone) == 0
    same_run(RunDirectory(tmp_path / "alone"), reference)


def test_bad_dispatch_parameters_are_refused(tmp_path, children):
    ev = evolver(children, tmp_path, request_share=2.0)
    assert wait_exit(ev, timeout=60) == 2
    assert "queue_factor = 1.25 and request_share = 2.0: need 0 < request_share" in ev.output()


def test_killed_evolver_resumes_to_the_same_champion(tmp_path, children, reference):
    simulator(children, "sim")
    first = evolver(children, tmp_path)
    first.wait_for_line("generation 1:", timeout=120)
    first.proc.send_signal(signal.SIGKILL)
    first.proc.wait(timeout=10)
    second = evolver(children, tmp_path, resume=True)
    assert wait_exit(second) == 0
    assert "generations done" in second.output()
    same_run(RunDirectory(tmp_path), reference)


def test_bad_and_foreign_messages(tmp_path, children, ros, reference):
    """A malformed genome gets an error result and the simulator keeps serving; results with
    a foreign run id, an unknown request id or duplicates are ignored by the evolver."""
    results = []
    ros.node.create_subscription(EvaluationResult, RESULTS, results.append, WORK_QOS)
    pub = ros.node.create_publisher(EvaluationResult, RESULTS, WORK_QOS)
    ros.wait_for_subscribers(pub, count=1, timeout=60)       # this test's own subscription
    # The evolver waits for simulators, so it is alive to receive forged results first.
    ev = evolver(children, tmp_path, run_id="run-under-test")
    ros.wait_for_subscribers(pub, count=2, timeout=60)       # and the evolver's
    forged = [Evaluation(k, 1e9, (0.0, 0.0), {"steps": 1}) for k in range(20)]
    now = ros.node.get_clock().now().to_msg()
    for run_id, request_id in (("someone-else", 1), ("run-under-test", 10**9)):
        pub.publish(messages.result_to_msg(run_id, request_id, "x", forged, now))

    # A simulator gets a malformed genome (and a good one) beside the run's work.
    requests = ros.node.create_publisher(EvaluationRequest, REQUESTS, WORK_QOS)
    simulator(children, "sim")
    ros.wait_for_subscribers(requests, timeout=60)
    genome = reference.champion().genome
    bad = messages.genome_to_msg(genome)
    bad.conn_out = [99] * len(bad.conn_out)                 # unknown destination nodes
    episode = messages.episode_to_msg(reference.saved_config().episode.to_mapping())
    requests.publish(EvaluationRequest(run_id="probe", request_id=7, simulator_id="sim",
                                       episode=episode, episode_seeds=[1, 2],
                                       genomes=[bad, messages.genome_to_msg(genome)]))
    # Every real result is published a second time: duplicates.
    seen = set()

    def republish():
        for r in list(results):
            if r.run_id == "run-under-test" and r.request_id not in seen:
                seen.add(r.request_id)
                pub.publish(r)
        return ev.proc.poll() is not None
    ros.spin_until(republish, timeout=240, what="the evolver to finish")
    assert ev.proc.returncode == 0
    same_run(RunDirectory(tmp_path), reference)
    stats = RunDirectory(tmp_path).read_stats()
    assert stats[-1]["champion_fitness"] < 1e9                # the forged results were ignored
    reply = ros.spin_until(lambda: [r for r in results if r.request_id == 7], timeout=60,
                           what="the probe's result")[0]
    assert "unknown node 99" in reply.evaluations[0].error
    assert reply.evaluations[1].error == "" and reply.evaluations[1].steps > 0
