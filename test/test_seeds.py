"""Episode seeds and the reset they give: gymnasium's reset(seed=...), reproduced."""
import numpy as np
import pytest

from eneat_ros.sim.config import EpisodeConfig
from eneat_ros.sim.rollout import make_env
from eneat_ros.sim.pcg64 import reset_noise
from eneat_ros.sim.seeds import MAX_SEED, episode_seed, initial_state


def test_initial_state_is_gymnasiums_reset():
    env = make_env(EpisodeConfig(reset_noise_scale=0.1))
    sim = env.unwrapped
    for seed in (0, 1, 12345, 2 ** 32, 2 ** 63 + 5, MAX_SEED):
        env.reset(seed=seed)
        qpos, qvel = initial_state(seed, sim.init_qpos, sim.init_qvel, 0.1)
        assert qpos.tobytes() == sim.data.qpos.tobytes()
        assert qvel.tobytes() == sim.data.qvel.tobytes()
    env.close()


def test_reset_noise_is_numpys_default_rng_uniform():
    """SeedSequence and PCG64 in numba, against numpy, on seeds of one and two 32-bit
    words, the edges between them, and draws of several lengths."""
    rng = np.random.default_rng(5)
    seeds = [0, 1, 2 ** 32 - 1, 2 ** 32, 2 ** 63, MAX_SEED, *range(2, 200)]
    seeds += rng.integers(0, 2 ** 32, 300, dtype=np.uint64).tolist()
    seeds += rng.integers(0, MAX_SEED, 1000, dtype=np.uint64, endpoint=True).tolist()
    for n, (low, high) in ((18, (-5e-3, 5e-3)), (1, (0.0, 1.0)), (40, (-3.0, 7.5))):
        out = np.empty(n)
        for seed in seeds:
            reset_noise(np.uint64(seed), low, high, out)
            want = np.random.default_rng(seed).uniform(low, high, n)
            assert out.tobytes() == want.tobytes(), (seed, n)


def test_seeds_out_of_range_are_refused():
    for bad in (-1, 2 ** 64, 1.5, True, "3"):
        with pytest.raises(ValueError,
                           match=r"episode seed .* is not an integer in \[0, 2\*\*64\)"):
            initial_state(bad, np.zeros(9), np.zeros(9), 0.1)


def test_episode_seed():
    assert episode_seed(3, 7) == episode_seed(3, 7)
    assert len({episode_seed(r, k) for r in range(5) for k in range(50)}) == 250
    # the derivation is part of the replay contract: changing it changes every rollout
    assert episode_seed(0, 0) == int(np.random.SeedSequence([0, 0]).generate_state(
        1, np.uint64)[0])
    with pytest.raises(ValueError):
        episode_seed(-1, 3)
