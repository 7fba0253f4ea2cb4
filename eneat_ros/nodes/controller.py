"""The controller node: a champion network driving a walker, in the ROS way other tools use.

- mode `sim`: steps its own Walker2d-v5 (the champion's episode settings) in real time and
  publishes walker/joint_states (sensor_msgs/JointState, the model's six joints),
  walker/odom (nav_msgs/Odometry of the torso, in the x-z plane) and walker/command
  (std_msgs/Float64MultiArray, the six actions, what ros2_control's forward command
  controller takes); when the walker falls the episode restarts with the next seed.
- mode `external`: drives any walker from walker/observation (Float64MultiArray, the 17
  Walker2d observations) to walker/command.

The network comes from `champion_file` and/or the latched eneat/champion topic; a new
champion is swapped in between two steps. An invalid champion (file or message) is refused
with the reason logged, and the controller keeps driving with the network it had.
"""
from __future__ import annotations

import math

import numpy as np
from eneat_interfaces.msg import Genome as GenomeMsg
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from .. import messages
from ..neat.champion import read_champion
from ..neat.checkpoint import CheckpointError
from ..neat.config import ConfigError
from ..neat.genome import GenomeError
from ..neat.network import FeedForwardNetwork
from ..sim.config import EpisodeConfig
from ..sim.rollout import NUM_INPUTS, NUM_OUTPUTS, make_env
from .common import CHAMPION, LATCHED_QOS, NodeExit, declare, run

JOINT_STATES, ODOM, COMMAND, OBSERVATION = ("walker/joint_states", "walker/odom",
                                            "walker/command", "walker/observation")


class Controller(Node):
    def __init__(self) -> None:
        super().__init__("controller")
        champion_file = declare(self, "champion_file", "", "champion.json to drive with")
        follow = declare(self, "follow_champion", True, "swap to each new champion published "
                         "on eneat/champion")
        self.mode = declare(self, "mode", "sim", "'sim': drive a built-in Walker2d; "
                            "'external': observations in, commands out")
        rate = declare(self, "rate_hz", 0.0, "sim mode: control steps per second (0: real "
                       "time, 1 / (timestep * frame_skip))")
        self.seed = declare(self, "seed", 0, "sim mode: episode seed of the first episode")
        if self.mode not in ("sim", "external"):
            raise NodeExit(2, f"parameter mode = {self.mode!r}: expected 'sim' or 'external'")
        self.net: FeedForwardNetwork | None = None
        self.champion_key = None
        episode = EpisodeConfig(terminate_when_unhealthy=True)
        if champion_file:
            try:
                champ = read_champion(champion_file)
                settings = {k: v for k, v in champ.evaluation.items() if k != "episode_seed"}
                episode = EpisodeConfig.from_mapping(settings, f"{champion_file}: evaluation")
                self._use(champ.genome, f"file {champion_file}")
            except (CheckpointError, ConfigError, GenomeError) as exc:
                if not follow:
                    raise NodeExit(2, f"champion refused: {exc}") from exc
                self.get_logger().error(f"champion refused: {exc}; waiting for eneat/champion")
        elif not follow:
            raise NodeExit(2, "no champion: set champion_file or follow_champion:=true")
        if follow:
            self.create_subscription(GenomeMsg, CHAMPION, self.on_champion, LATCHED_QOS)
        self.command = self.create_publisher(Float64MultiArray, COMMAND, 10)
        if self.mode == "sim":
            self.env = make_env(episode)
            self.obs, _ = self.env.reset(seed=self.seed)
            sim = self.env.unwrapped
            self.gear = sim.model.actuator_gear[:, 0].copy()
            self.joint_names = [sim.model.joint(i).name for i in range(3, sim.model.njnt)]
            self.joint_states = self.create_publisher(JointState, JOINT_STATES, 10)
            self.odom = self.create_publisher(Odometry, ODOM, 10)
            self.create_timer(1.0 / rate if rate > 0 else sim.dt, self.step)
        else:
            self.create_subscription(Float64MultiArray, OBSERVATION, self.on_observation, 10)
        self.get_logger().info(f"controller ({self.mode}) ready"
                               + (f", champion {self.champion_key}" if self.net else ""))

    # ----------------------------------------------------------------------- champions
    def _use(self, genome, source: str) -> None:
        """Compile and swap in; raises GenomeError (the old network stays) if it cannot."""
        net = FeedForwardNetwork.create(genome, NUM_INPUTS, NUM_OUTPUTS)
        self.net, self.champion_key = net, genome.key
        self.get_logger().info(f"driving with champion {genome.key} from {source}")

    def on_champion(self, msg: GenomeMsg) -> None:
        try:
            self._use(messages.genome_from_msg(msg, "eneat/champion"), "eneat/champion")
        except GenomeError as exc:
            self.get_logger().error(f"champion refused: {exc}; keeping champion "
                                    f"{self.champion_key}")

    # ----------------------------------------------------------------------- control
    def _act(self, observation) -> list[float] | None:
        if self.net is None:
            return None
        try:
            action = self.net.activate(observation)
        except OverflowError:
            self.get_logger().error("network overflow; command not sent")
            return None
        msg = Float64MultiArray(data=action)
        self.command.publish(msg)
        return action

    def on_observation(self, msg: Float64MultiArray) -> None:
        obs = list(msg.data)
        if len(obs) != NUM_INPUTS or not all(math.isfinite(v) for v in obs):
            self.get_logger().warning(f"observation refused: expected {NUM_INPUTS} finite "
                                      f"numbers, got {len(obs)}")
            return
        self._act(obs)

    def step(self) -> None:
        action = self._act(self.obs.tolist())
        if action is None:
            return
        self.obs, _, terminated, truncated, _ = self.env.step(np.array(action))
        if terminated or truncated:
            self.seed += 1
            self.obs, _ = self.env.reset(seed=self.seed)
        self._publish_state(action)

    def _publish_state(self, action: list[float]) -> None:
        data = self.env.unwrapped.data
        qpos, qvel = data.qpos, data.qvel
        stamp = self.get_clock().now().to_msg()
        js = JointState(name=self.joint_names, position=qpos[3:].tolist(),
                        velocity=qvel[3:].tolist(),
                        effort=(np.asarray(action) * self.gear).tolist())
        js.header.stamp = stamp
        self.joint_states.publish(js)
        odom = Odometry(child_frame_id="torso")
        odom.header.stamp = stamp
        odom.header.frame_id = "odom"
        odom.pose.pose.position.x, odom.pose.pose.position.z = float(qpos[0]), float(qpos[1])
        pitch = float(qpos[2])
        odom.pose.pose.orientation = Quaternion(x=0.0, y=math.sin(pitch / 2), z=0.0,
                                                w=math.cos(pitch / 2))
        odom.twist.twist.linear.x, odom.twist.twist.linear.z = float(qvel[0]), float(qvel[1])
        odom.twist.twist.angular.y = float(qvel[2])
        self.odom.publish(odom)

    def destroy_node(self) -> None:
        if self.mode == "sim" and hasattr(self, "env"):
            self.env.close()
        super().destroy_node()


def main() -> None:
    run(Controller, "controller")


if __name__ == "__main__":
    main()
