"""Rewards as functions of the simulator state, for one simulation or many at once.

Each reward works on arrays with a leading simulation axis, as `mujoco.batch.Batch`'s bound
fields are, and has a front end for one `MjData`, so that the same object (and the same
arithmetic, hence the same bits) serves the batched rollout and a plain gymnasium loop:

    leg = IndependentLeg(env.unwrapped.model, th_r, th_l, lope_sigma)
    obs, _ = env.reset(seed=seed); leg.reset(env.unwrapped.data)
    ... obs, r, term, trunc, _ = env.step(action); leg.step(env.unwrapped.data) ...
    fitness = leg.value()

The arithmetic of one simulation's step is a numba function (`leg_step`, `gym_step`) that
the classes loop over the simulations and that the batched rollout calls from its own fused
kernel (`kernel_args` are its state and constants). Only IEEE arithmetic and the C library's
exp are used, one simulation at a time, so a reward never depends on how many simulations
were computed with it.
"""
from __future__ import annotations

import math

import mujoco
import numba
import numpy as np


class IndependentLeg:
    """The paper's Independent Leg reward (section 3.2, Algorithm 2, equation (1)).

    Per control step, with Δ the torso's x advance since the previous step and d the lope
    (the horizontal distance between the centres of the two feet):

        if Δ > 0 and at least one foot touches the floor and no leg is lifted above the
        torso:
            r = d * exp(-(d - th_l)^2 / (2 lope_sigma^2)) * min(Δ, th_r)
            credited to the leg whose foot is in front (larger x; the right leg on a tie)
    and at the end R = L_l + L_r - |L_l - L_r| (twice the smaller leg's total).

    - a foot touches the floor when MuJoCo's plane-capsule test would make a contact
      between its capsule and the floor plane: the lower end sphere's centre is at most a
      radius above z = 0 (the floor plane, zero margins). This reads the same derived
      fields on a plain MjData and on a batch, and agrees with `MjData.contact`.
    - a leg is lifted above the torso when its knee or its foot centre is higher than the
      hips (the thigh joints, at the bottom of the torso): thighs raised past the
      horizontal, the paper's "high knees" that it calls unnatural.

    Positions are MuJoCo's derived fields after `mj_step`, as gymnasium leaves them.
    """

    def __init__(self, model: mujoco.MjModel, th_r: float, th_l: float, lope_sigma: float,
                 n: int = 1):
        jid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        gid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        hip, knees = jid("thigh_joint"), [jid("leg_joint"), jid("leg_left_joint")]
        self._feet = [gid("foot_geom"), gid("foot_left_geom")]  # right, left
        floor = gid("floor")
        if min([hip, floor] + knees + self._feet) < 0:
            raise ValueError("not a Walker2d model: missing thigh/leg joints, foot geoms or "
                             "floor")
        if (model.geom_type[floor] != mujoco.mjtGeom.mjGEOM_PLANE or
                model.geom_pos[floor].any() or model.geom_margin[self._feet + [floor]].any()):
            raise ValueError("the foot contact test assumes a level floor plane at z = 0 "
                             "and zero margins")
        self._geometry = np.array([hip, *knees, *self._feet], np.int64)
        radius, half = model.geom_size[self._feet, 0], model.geom_size[self._feet, 1]
        self._constants = np.array([*radius, *half, th_r, th_l, 2.0 * lope_sigma * lope_sigma])
        self.th_r, self.th_l = th_r, th_l
        self.left, self.right, self._x = np.zeros(n), np.zeros(n), np.zeros(n)

    @property
    def kernel_args(self) -> tuple:
        """What `leg_step` takes after the simulation index and the state arrays."""
        return self._geometry, self._constants, self._x, self.left, self.right

    # ------------------------------------------------------------------ many simulations
    def reset_many(self, ids, qpos: np.ndarray) -> None:
        """Start the episodes of simulations `ids`; qpos is [n, nq], all simulations."""
        for k in np.asarray(ids, np.intp).reshape(-1):
            leg_reset(k, qpos, *self.kernel_args)

    def step_many(self, qpos: np.ndarray, xanchor: np.ndarray, geom_xpos: np.ndarray,
                  geom_xmat: np.ndarray) -> None:
        """Credit one control step to every simulation (arrays [n, ...] as MjData's)."""
        _leg_steps(qpos, xanchor, geom_xpos, geom_xmat, self.kernel_args)

    def feet_on_floor(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray) -> np.ndarray:
        """[n, 2] (right, left): would MuJoCo make a contact between the foot and the
        floor?"""
        out = np.zeros((len(geom_xpos), 2), bool)
        for k in range(len(geom_xpos)):
            for side in range(2):
                out[k, side] = _on_floor(geom_xpos, geom_xmat, self._geometry,
                                         self._constants, k, side)
        return out

    def values(self) -> np.ndarray:
        """R of every simulation (`leg_value`)."""
        return np.array([leg_value(k, *self.kernel_args) for k in range(len(self.left))])

    # ------------------------------------------------------------------ one simulation
    def reset(self, data: mujoco.MjData) -> None:
        self.reset_many([0], data.qpos[None])

    def step(self, data: mujoco.MjData) -> None:
        self.step_many(data.qpos[None], data.xanchor[None], data.geom_xpos[None],
                       data.geom_xmat[None])

    def value(self) -> float:
        return float(self.values()[0])


@numba.njit(cache=True)
def _on_floor(geom_xpos, geom_xmat, geometry, constants, k, side):
    """MuJoCo's plane-capsule test (mjc_PlaneCapsule, zero margins, the floor at z = 0) for
    foot `side` (0 right, 1 left): a contact when an end sphere's centre, z +- axis_z *
    half-length, is at most a radius high; the lower one is z - |axis_z * half-length|."""
    g = geometry[3 + side]
    low = geom_xpos[k, g, 2] - abs(geom_xmat[k, g, 8] * constants[2 + side])
    return not low > constants[side]


@numba.njit(cache=True)
def leg_reset(k, qpos, geometry, constants, x, left, right):
    """Simulation k starts an episode: nothing credited, the torso at qpos[k, 0]."""
    x[k] = qpos[k, 0]
    left[k] = 0.0
    right[k] = 0.0


@numba.njit(cache=True)
def leg_step(k, qpos, xanchor, geom_xpos, geom_xmat, geometry, constants, x, left, right):
    """One control step of simulation k (IndependentLeg's rule)."""
    delta = qpos[k, 0] - x[k]
    x[k] = qpos[k, 0]
    if not delta > 0.0:
        return
    hip = xanchor[k, geometry[0], 2]
    right_foot, left_foot = geometry[3], geometry[4]
    if not (xanchor[k, geometry[1], 2] < hip and xanchor[k, geometry[2], 2] < hip and
            geom_xpos[k, right_foot, 2] < hip and geom_xpos[k, left_foot, 2] < hip):
        return
    if not (_on_floor(geom_xpos, geom_xmat, geometry, constants, k, 0) or
            _on_floor(geom_xpos, geom_xmat, geometry, constants, k, 1)):
        return
    right_x, left_x = geom_xpos[k, right_foot, 0], geom_xpos[k, left_foot, 0]
    th_r, th_l, two_var = constants[4], constants[5], constants[6]
    lope = abs(left_x - right_x)
    err = lope - th_l
    r = lope * math.exp(-(err * err) / two_var) * (delta if delta < th_r else th_r)
    if left_x > right_x:
        left[k] += r
    else:
        right[k] += r


@numba.njit(cache=True)
def leg_value(k, geometry, constants, x, left, right):
    """R = L_l + L_r - |L_l - L_r| of simulation k."""
    return left[k] + right[k] - abs(left[k] - right[k])


@numba.njit(cache=True)
def _leg_steps(qpos, xanchor, geom_xpos, geom_xmat, leg):
    for k in range(qpos.shape[0]):
        leg_step(k, qpos, xanchor, geom_xpos, geom_xmat, *leg)


class GymReward:
    """Walker2d-v5's reward and health check for many simulations, in gymnasium's order of
    operations (gymnasium/envs/mujoco/walker2d_v5.py, default weights), so that a batched
    rollout's return equals the environment's bit for bit:

        (forward_weight * ((x_after - x_before) / dt) + healthy * healthy_reward)
            - ctrl_cost_weight * sum(action ** 2)

    with the sum of squares added in order, as numpy's `np.sum` adds six numbers (tested
    equal on many rows).
    """

    def __init__(self, dt: float, healthy_z: tuple[float, float],
                 healthy_angle: tuple[float, float]):
        self.dt = dt
        self._bounds = np.array([healthy_z[0], healthy_z[1], healthy_angle[0],
                                 healthy_angle[1]], np.float64)

    @property
    def kernel_args(self) -> tuple:
        """(dt for `gym_step`, bounds for `is_healthy`)."""
        return self.dt, self._bounds

    def healthy(self, qpos: np.ndarray) -> np.ndarray:
        """min_z < z < max_z and min_angle < angle < max_angle, (z, angle) = qpos[1:3]."""
        return np.array([is_healthy(k, qpos, self._bounds) for k in range(len(qpos))], bool)

    def __call__(self, x_before: np.ndarray, qpos: np.ndarray, action: np.ndarray,
                 healthy: np.ndarray) -> np.ndarray:
        return np.array([gym_step(k, x_before, qpos, action, bool(healthy[k]), self.dt)
                         for k in range(len(qpos))])


@numba.njit(cache=True)
def is_healthy(k, qpos, bounds):
    z, angle = qpos[k, 1], qpos[k, 2]
    return bounds[0] < z < bounds[1] and bounds[2] < angle < bounds[3]


FORWARD_WEIGHT, CTRL_COST_WEIGHT, HEALTHY_REWARD = 1.0, 1e-3, 1.0


@numba.njit(cache=True)
def gym_step(k, x_before, qpos, action, healthy, dt):
    """Walker2d-v5's reward of simulation k's step."""
    forward = FORWARD_WEIGHT * ((qpos[k, 0] - x_before[k]) / dt)
    rewards = forward + (HEALTHY_REWARD if healthy else 0.0)
    squares = 0.0
    for a in action[k]:
        squares += a * a
    return rewards - CTRL_COST_WEIGHT * squares
