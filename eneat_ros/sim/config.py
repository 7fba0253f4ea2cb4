"""The episode: which environment, how long, and which reward is the fitness.

Keys are flat because they double as ROS parameters of the evolver node. The reward
parameters' defaults come from the walker's own geometry; the README's section on the
Independent Leg reward gives the derivation.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..neat.config import ConfigError, build, check_fields, param, to_mapping

REWARDS = ("independent_leg", "distance", "gym")

# Defaults of the Independent Leg reward (the paper gives no values), from Walker2d-v5's
# geometry (gymnasium's walker2d_v5.xml, metres): top of the torso at z 1.50, hips at 1.05,
# knees 0.60, ankles 0.10, soles 0.04 -> standing height H ~ 1.46, leg (hip to sole) l ~ 1.01.
# A human (H ~ 1.75, leg ~ 0.93) steps ~0.41 H and walks at ~1.4 m/s; at the same Froude
# number v^2/(g l) the walker's pace is 1.4 * sqrt(1.01 / 0.93) ~ 1.46 m/s.
TH_R = 0.0117       # 1.46 m/s x 0.008 s (timestep 0.002 x frame_skip 4) per control step
TH_L = 0.6          # 0.41 x 1.46 m between the feet
LOPE_SIGMA = 0.2    # a third of TH_L: half the ideal lope keeps 32 % of the weight


@dataclass(frozen=True)
class EpisodeConfig:
    env_id: str = param("Walker2d-v5", "gymnasium environment", choices=("Walker2d-v5",))
    max_steps: int = param(5000, "control steps before an episode is truncated (the paper: "
                           "5000)", min=1)
    frame_skip: int = param(4, "MuJoCo steps per control step (the paper: 4)", min=1)
    terminate_when_unhealthy: bool = param(True, "end an episode when the walker falls "
                                           "(torso height or angle out of range)")
    reset_noise_scale: float = param(5e-3, "half-width of the uniform noise added to the "
                                     "initial joint positions and velocities", min=0.0)
    healthy_z_min: float = param(0.8, "lowest healthy torso height")
    healthy_z_max: float = param(2.0, "highest healthy torso height")
    healthy_angle_min: float = param(-1.0, "lowest healthy torso pitch (rad)")
    healthy_angle_max: float = param(1.0, "highest healthy torso pitch (rad)")
    reward: str = param("independent_leg", "what the fitness is: 'independent_leg' (the "
                        "paper's), 'distance' (torso x travelled) or 'gym' (the "
                        "Walker2d-v5 return)", choices=REWARDS)
    th_r: float = param(TH_R, "independent_leg: most torso advance (m) credited per control "
                        "step, a walking pace times the control step", min=0.0)
    th_l: float = param(TH_L, "independent_leg: ideal lope (m), the horizontal distance "
                        "between the feet the Gaussian weight peaks at", min=0.0)
    lope_sigma: float = param(LOPE_SIGMA, "independent_leg: width (m) of the Gaussian "
                              "weight around th_l", min=1e-6)

    def __post_init__(self) -> None:
        check_fields(self)
        for what in ("z", "angle"):
            lo, hi = getattr(self, f"healthy_{what}_min"), getattr(self, f"healthy_{what}_max")
            if lo >= hi:
                raise ConfigError(f"healthy_{what}_min ({lo}) must be less than "
                                  f"healthy_{what}_max ({hi})")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], where: str = "episode") -> "EpisodeConfig":
        """Build from a flat mapping; unknown keys are an error."""
        return build(cls, mapping, where)

    def to_mapping(self) -> dict[str, Any]:
        return to_mapping(self)

    def gym_kwargs(self) -> dict[str, Any]:
        """`gymnasium.make(env_id, **kwargs)` arguments for this episode."""
        return {"max_episode_steps": self.max_steps, "frame_skip": self.frame_skip,
                "terminate_when_unhealthy": self.terminate_when_unhealthy,
                "reset_noise_scale": self.reset_noise_scale,
                "healthy_z_range": (self.healthy_z_min, self.healthy_z_max),
                "healthy_angle_range": (self.healthy_angle_min, self.healthy_angle_max)}
