"""Episode seeds and the initial state they give.

An evaluation is fully determined by (genome, episode seed), and the seed by (run seed,
genome key), so any simulator on any host computes the same rollout (DESIGN.md).

The batched rollout computes the reset noise with `pcg64.reset_noise`, numpy's generator
reimplemented in numba (tested equal to `initial_state` on thousands of seeds).
"""
from __future__ import annotations

import numpy as np

MAX_SEED = 2 ** 64 - 1   # episode seeds are uint64, as on the wire


def episode_seed(run_seed: int, genome_key: int) -> int:
    """A seed for genome `genome_key`'s episode in run `run_seed`, mixed by SeedSequence so
    that nearby keys give unrelated episodes; the same on every process and host."""
    if run_seed < 0 or genome_key < 0:
        raise ValueError(f"run seed and genome key must be >= 0, got {run_seed}, {genome_key}")
    return int(np.random.SeedSequence([run_seed, genome_key]).generate_state(1, np.uint64)[0])


def initial_state(seed: int, init_qpos: np.ndarray, init_qvel: np.ndarray,
                  noise_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel after `env.reset(seed=seed)` of a gymnasium MuJoCo locomotion env.

    gymnasium seeds `np_random` with Generator(PCG64(SeedSequence(seed)))
    (gymnasium.utils.seeding.np_random) and Walker2d's reset_model draws the qpos noise,
    then the qvel noise, uniform in [-scale, scale]; uniform draws its doubles one after
    another, so one draw of nq + nv is the two draws of reset_model.
    """
    nq = len(init_qpos)
    noise = np.random.default_rng(check_seed(seed)).uniform(-noise_scale, noise_scale,
                                                            nq + len(init_qvel))
    return init_qpos + noise[:nq], init_qvel + noise[nq:]


def check_seed(seed) -> int:
    """`seed` as an int, if it is one an episode can have (uint64, as on the wire)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or \
            not 0 <= seed <= MAX_SEED:
        raise ValueError(f"episode seed {seed!r} is not an integer in [0, 2**64)")
    return int(seed)
