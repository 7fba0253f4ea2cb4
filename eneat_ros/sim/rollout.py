"""The reference rollout: one genome, one plain gymnasium loop.

This is the definition every faster evaluator is tested against, and what a champion file
is replayed with (DESIGN.md): `gymnasium.make('Walker2d-v5', ...)`, `env.reset(seed=...)`,
`FeedForwardNetwork.activate` on the observation, `env.step`. It is written the way a
gymnasium user would write it, so that "bit-exact with the reference" means bit-exact with
what anyone can rerun.
"""
from __future__ import annotations

import math
from typing import Callable

import gymnasium
import numpy as np

from ..neat.evaluation import Evaluation
from ..neat.genome import Genome, GenomeError
from ..neat.network import FeedForwardNetwork
from .config import EpisodeConfig
from .rewards import IndependentLeg

NUM_INPUTS, NUM_OUTPUTS = 17, 6     # Walker2d-v5: observation and action sizes
BEHAVIOUR_X_SCALE = 7.0             # the paper: final torso x / 7, "an acceptable distance"


def champion_episode(champion, where: str) -> tuple[EpisodeConfig, int]:
    """The episode and seed a champion file (neat.champion.Champion) was evaluated with."""
    from ..neat.checkpoint import CheckpointError

    settings = dict(champion.evaluation)
    seed = settings.pop("episode_seed", None)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise CheckpointError(f"{where}: evaluation.episode_seed missing or not an integer")
    return EpisodeConfig.from_mapping(settings, f"{where}: evaluation"), seed


def make_env(episode: EpisodeConfig) -> gymnasium.Env:
    return gymnasium.make(episode.env_id, **episode.gym_kwargs())


def rollout_gymnasium(genome: Genome, seed: int, episode: EpisodeConfig,
                      env: gymnasium.Env | None = None,
                      on_step: Callable[[gymnasium.Env, int], None] | None = None) -> Evaluation:
    """Evaluate `genome` for one episode seeded `seed`. Pass `env` (from make_env(episode))
    to reuse one environment across calls; reset(seed=...) makes each call independent.
    `on_step(env, steps)` is called after the reset (steps 0) and after every step, to
    watch the episode (e.g. render it) without changing it."""
    try:
        net = FeedForwardNetwork.create(genome, NUM_INPUTS, NUM_OUTPUTS)
    except GenomeError as exc:
        return failed(genome.key, str(exc))
    own = env is None
    env = make_env(episode) if own else env
    try:
        obs, _ = env.reset(seed=seed)
        sim = env.unwrapped
        leg = IndependentLeg(sim.model, episode.th_r, episode.th_l, episode.lope_sigma)
        leg.reset(sim.data)
        x_start = float(sim.data.qpos[0])
        gym_return, steps = 0.0, 0
        if on_step is not None:
            on_step(env, steps)
        while True:
            try:
                action = np.array(net.activate(obs.tolist()))
            except OverflowError:
                return failed(genome.key, overflow_error(steps))
            obs, reward, terminated, truncated, _ = env.step(action)
            gym_return += reward
            steps += 1
            leg.step(sim.data)
            if on_step is not None:
                on_step(env, steps)
            if terminated or truncated:
                break
        x_end = float(sim.data.qpos[0])
    finally:
        if own:
            env.close()
    return evaluation(genome.key, episode, leg.value(), gym_return, x_end - x_start, steps,
                      x_end)


def evaluation(key: int, episode: EpisodeConfig, independent_leg: float, gym_return: float,
               distance: float, steps: int, x_end: float) -> Evaluation:
    """The record of one episode: every measure, whichever of them is the fitness."""
    measures = {"independent_leg": float(independent_leg), "gym": float(gym_return),
                "distance": float(distance)}
    return Evaluation(key=key, fitness=measures[episode.reward],
                      behaviour=(float(independent_leg), float(x_end) / BEHAVIOUR_X_SCALE),
                      metrics={"gym_return": float(gym_return), "distance": float(distance),
                               "steps": int(steps)})


def overflow_error(step: int) -> str:
    return (f"network overflow at step {step}: an activation (square or cube) of a value "
            "too large for a float")


def failed(key: int, error: str) -> Evaluation:
    """A genome that could not be evaluated: fitness -inf, the worst, so that evolution
    ranks it last without special cases; no behaviour, no metrics."""
    return Evaluation(key=key, fitness=-math.inf, error=error)
