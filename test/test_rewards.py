"""Rewards: the Independent Leg rule on hand-made states, its foot contact test against
MuJoCo's contacts, and the gym reward against gymnasium's, step by step."""
import math

import mujoco
import numpy as np
import pytest

from eneat_ros.sim.config import EpisodeConfig
from eneat_ros.sim.rewards import GymReward, IndependentLeg
from eneat_ros.sim.rollout import make_env


@pytest.fixture(scope="module")
def env():
    env = make_env(EpisodeConfig(max_steps=3000, terminate_when_unhealthy=False))
    yield env
    env.close()


def ids(model, kind, *names):
    return [mujoco.mj_name2id(model, kind, n) for n in names]


class State:
    """Hand-made derived fields of n simulations: hips at z 1.0, knees 0.5, feet resting
    flat on the floor (centre z = radius) at the given x."""

    def __init__(self, model, n):
        self.model = model
        self.qpos = np.zeros((n, model.nq))
        self.xanchor = np.zeros((n, model.njnt, 3))
        self.geom_xpos = np.zeros((n, model.ngeom, 3))
        self.geom_xmat = np.zeros((n, model.ngeom, 9))
        self.hip, self.knee_r, self.knee_l = ids(model, mujoco.mjtObj.mjOBJ_JOINT,
                                                 "thigh_joint", "leg_joint", "leg_left_joint")
        self.foot_r, self.foot_l = ids(model, mujoco.mjtObj.mjOBJ_GEOM, "foot_geom",
                                       "foot_left_geom")
        self.xanchor[:, self.hip, 2] = 1.0
        self.xanchor[:, [self.knee_r, self.knee_l], 2] = 0.5
        # capsules lying along x: their axis (local z) is world x, so axis z is 0
        self.geom_xmat[:, :, 2] = 1.0
        self.geom_xpos[:, [self.foot_r, self.foot_l], 2] = 0.06

    def feet(self, right_x, left_x):
        self.geom_xpos[:, self.foot_r, 0] = right_x
        self.geom_xpos[:, self.foot_l, 0] = left_x

    def step(self, leg, x):
        self.qpos[:, 0] = x
        leg.step_many(self.qpos, self.xanchor, self.geom_xpos, self.geom_xmat)


def test_independent_leg_rule(env):
    model = env.unwrapped.model
    th_r, th_l, sigma = 0.01, 0.6, 0.2
    leg = IndependentLeg(model, th_r, th_l, sigma, n=1)
    s = State(model, 1)
    leg.reset_many([0], s.qpos)
    gauss = lambda d: d * math.exp(-((d - th_l) ** 2) / (2 * sigma ** 2))

    s.feet(0.0, 0.5)            # left in front, lope 0.5; advance 0.004 < th_r
    s.step(leg, 0.004)
    left = gauss(0.5) * 0.004
    assert leg.left[0] == pytest.approx(left) and leg.right[0] == 0.0

    s.feet(0.9, 0.3)            # right in front, lope 0.6 (the peak); advance capped
    s.step(leg, 0.004 + 0.05)
    right = gauss(0.6) * th_r
    assert leg.right[0] == pytest.approx(right) and leg.left[0] == pytest.approx(left)

    s.step(leg, 0.004 + 0.05 - 0.01)   # going backwards: nothing
    s.step(leg, 0.004 + 0.05 - 0.01)   # standing still: nothing
    assert (leg.left[0], leg.right[0]) == (pytest.approx(left), pytest.approx(right))

    x = 0.044
    for lift in ("feet", "knee", "foot"):   # no foot down; a knee / a foot above the hips
        saved = (s.geom_xpos.copy(), s.xanchor.copy())
        if lift == "feet":
            s.geom_xpos[:, [s.foot_r, s.foot_l], 2] = 0.2
        elif lift == "knee":
            s.xanchor[:, s.knee_l, 2] = 1.01
        else:
            s.geom_xpos[:, s.foot_r, 2] = 1.2
        x += 0.005
        s.step(leg, x)
        assert (leg.left[0], leg.right[0]) == (pytest.approx(left), pytest.approx(right))
        s.geom_xpos, s.xanchor = saved
    assert leg.value() == pytest.approx(left + right - abs(left - right))
    assert leg.value() == pytest.approx(2 * min(left, right))


def test_independent_leg_many_is_one_at_a_time(env):
    """Each simulation of a vectorised reward gets exactly what it would alone."""
    model = env.unwrapped.model
    rng = np.random.default_rng(0)
    n = 9
    many = IndependentLeg(model, 0.01, 0.6, 0.2, n=n)
    ones = [IndependentLeg(model, 0.01, 0.6, 0.2) for _ in range(n)]
    s = State(model, n)
    many.reset_many(np.arange(n), s.qpos)
    for i, one in enumerate(ones):
        one.reset_many([0], s.qpos[i:i + 1])
    x = np.zeros(n)
    for _ in range(200):
        x += rng.normal(0.004, 0.01, n)
        s.feet(rng.normal(0, 0.5, n), rng.normal(0, 0.5, n))
        s.geom_xpos[:, [s.foot_r, s.foot_l], 2] = rng.uniform(0.0, 0.12, (n, 2))
        s.step(many, x)
        for i, one in enumerate(ones):
            one.step_many(s.qpos[i:i + 1], s.xanchor[i:i + 1], s.geom_xpos[i:i + 1],
                          s.geom_xmat[i:i + 1])
    assert (many.values() > 0).sum() >= n - 1
    assert many.values().tobytes() == np.concatenate([o.values() for o in ones]).tobytes()


def test_foot_contact_test_agrees_with_mujoco_contacts(env):
    sim = env.unwrapped
    model, data = sim.model, sim.data
    floor, = ids(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    feet = ids(model, mujoco.mjtObj.mjOBJ_GEOM, "foot_geom", "foot_left_geom")
    leg = IndependentLeg(model, 0.01, 0.6, 0.2)
    rng = np.random.default_rng(0)
    touching = np.zeros(2, int)
    for episode in range(3):
        env.reset(seed=episode)
        for t in range(600):
            if t % 10 == 0:
                action = rng.uniform(-1, 1, 6)
            env.step(action)
            contact = [any({c.geom1, c.geom2} == {f, floor} for c in data.contact[:data.ncon])
                       for f in feet]
            geometric = leg.feet_on_floor(data.geom_xpos[None], data.geom_xmat[None])[0]
            assert geometric.tolist() == contact, (episode, t)
            touching += contact
    assert touching.min() > 100   # the test saw plenty of both


def test_gym_reward_is_gymnasiums(env):
    sim = env.unwrapped
    gym = GymReward(sim.dt, (0.8, 2.0), (-1.0, 1.0))
    rng = np.random.default_rng(1)
    env.reset(seed=5)
    healthy_seen = set()
    for t in range(800):
        action = rng.uniform(-1.5, 1.5, 6)
        x_before = np.array([sim.data.qpos[0]])
        _, reward, terminated, _, _ = env.step(action)
        qpos = sim.data.qpos[None]
        healthy = gym.healthy(qpos)
        assert bool(healthy[0]) == sim.is_healthy
        healthy_seen.add(bool(healthy[0]))
        ours = gym(x_before, qpos, action[None], healthy)[0]
        assert np.float64(ours).tobytes() == np.float64(reward).tobytes(), t
    assert healthy_seen == {True, False}


def test_gymnasium_loop_front_end(env):
    """The reward as a gymnasium user would attach it (the module docstring's example)."""
    sim = env.unwrapped
    leg = IndependentLeg(sim.model, 0.0117, 0.6, 0.2)
    env.reset(seed=3)
    leg.reset(sim.data)
    for _ in range(50):
        env.step(np.full(6, 0.3))
        leg.step(sim.data)
    assert isinstance(leg.value(), float) and leg.value() >= 0.0


def test_not_a_walker():
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom name='floor' "
                                           "type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match="not a Walker2d model"):
        IndependentLeg(model, 0.01, 0.6, 0.2)


def test_gym_reward_rows_are_one_action_at_a_time():
    """The batched reward reduces each row as gymnasium reduces its one action."""
    rng = np.random.default_rng(2)
    n = 5000
    gym = GymReward(0.008, (0.8, 2.0), (-1.0, 1.0))
    action = rng.normal(size=(n, 6)) * rng.choice([1e-3, 1.0, 30.0, 1e5], size=(n, 1))
    qpos = rng.normal(size=(n, 9))
    x_before = rng.normal(size=n)
    healthy = gym.healthy(qpos)
    many = gym(x_before, qpos, action, healthy)
    for i in range(n):
        forward = 1.0 * ((qpos[i, 0] - x_before[i]) / 0.008)
        want = (forward + bool(healthy[i]) * 1.0) - 1e-3 * np.sum(np.square(action[i]))
        assert np.float64(many[i]).tobytes() == np.float64(want).tobytes(), i
