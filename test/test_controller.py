"""The controller node: drives a walker from a champion, swaps champions live, refuses bad ones."""
import time

import pytest
from eneat_interfaces.msg import Genome as GenomeMsg
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from eneat_ros import messages
from eneat_ros.neat.network import FeedForwardNetwork
from eneat_ros.nodes.common import CHAMPION, LATCHED_QOS
from eneat_ros.run_config import RunConfig
from eneat_ros.run_dir import RunDirectory
from eneat_ros.training import train
from ros_helpers import ROOT

JOINTS = ["thigh_joint", "leg_joint", "foot_joint", "thigh_left_joint", "leg_left_joint",
          "foot_left_joint"]


@pytest.fixture(scope="module")
def champion_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("champion")
    config = RunConfig.from_file(ROOT / "config" / "nc_eneat.yaml", population_size=12,
                                 max_steps=100, max_generations=2)
    train(config, RunDirectory(path), slots=8, threads=1)
    return RunDirectory(path)


def controller(children, *params):
    args = [a for p in params for a in ("-p", p)]
    return children.python("-m", "eneat_ros.nodes.controller", "--ros-args", *args,
                           name="controller")


def test_sim_mode_publishes_at_its_rate_and_follows_new_champions(children, ros, champion_run):
    states, commands, odom = [], [], []
    ros.node.create_subscription(JointState, "walker/joint_states", states.append, 100)
    ros.node.create_subscription(Float64MultiArray, "walker/command", commands.append, 100)
    ros.node.create_subscription(Odometry, "walker/odom", odom.append, 100)
    ctl = controller(children, f"champion_file:={champion_run.champion_path}", "rate_hz:=50.0")
    first = champion_run.champion().genome
    ctl.wait_for_line(f"driving with champion {first.key}", timeout=30)
    ros.spin_until(lambda: len(states) > 5, what="joint states")
    n0, t0 = len(states), time.monotonic()
    ros.spin_until(lambda: time.monotonic() - t0 > 2.0, timeout=5)
    rate = (len(states) - n0) / (time.monotonic() - t0)
    assert 25 < rate < 75, f"{rate:.1f} Hz, expected about 50"
    assert list(states[-1].name) == JOINTS and len(states[-1].position) == 6
    assert len(commands[-1].data) == 6 and all(-30 <= v <= 30 for v in commands[-1].data)
    assert odom[-1].child_frame_id == "torso" and odom[-1].pose.pose.position.z > 0.5

    # A new champion on the topic is swapped in; a corrupt one is refused, the old one kept.
    pub = ros.node.create_publisher(GenomeMsg, CHAMPION, LATCHED_QOS)
    newer = first.copy(key=first.key + 1000)
    for c in newer.connections.values():
        c.weight = -c.weight
    pub.publish(messages.genome_to_msg(newer))
    ctl.wait_for_line(f"driving with champion {newer.key} from eneat/champion", timeout=20)
    broken = messages.genome_to_msg(newer)
    broken.key = 424242
    broken.num_inputs = 3
    pub.publish(broken)
    ctl.wait_for_line(f"champion refused: .* keeping champion {newer.key}", timeout=20)
    n1 = len(commands)
    ros.spin_until(lambda: len(commands) > n1 + 10, what="commands after the refusal")


def test_external_mode_maps_observations_to_the_networks_commands(children, ros, champion_run):
    commands = []
    ros.node.create_subscription(Float64MultiArray, "walker/command", commands.append, 100)
    obs_pub = ros.node.create_publisher(Float64MultiArray, "walker/observation", 10)
    ctl = controller(children, f"champion_file:={champion_run.champion_path}", "mode:=external",
                     "follow_champion:=false")
    ctl.wait_for_line("controller \\(external\\) ready", timeout=30)
    ros.wait_for_subscribers(obs_pub)
    obs = [0.1 * i - 0.5 for i in range(17)]
    obs_pub.publish(Float64MultiArray(data=[1.0, 2.0]))           # wrong size: refused
    ctl.wait_for_line("observation refused", timeout=20)
    obs_pub.publish(Float64MultiArray(data=obs))
    ros.spin_until(lambda: commands, what="a command")
    expected = FeedForwardNetwork.create(champion_run.champion().genome).activate(obs)
    assert list(commands[0].data) == expected                     # bit for bit


def test_corrupt_champion_file_is_refused(children, tmp_path):
    bad = tmp_path / "champion.json"
    bad.write_text('{"format": "eneat_ros/champion", "version": 1, "genome": {"key": 1}')
    ctl = controller(children, f"champion_file:={bad}", "follow_champion:=false")
    ctl.proc.wait(timeout=30)
    assert ctl.proc.returncode == 2
    assert "champion refused" in ctl.output() and "truncated or not JSON" in ctl.output()
