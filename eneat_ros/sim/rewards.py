"""Rewards as functions of the simulator state, for one simulation or many at once.

Each reward works on arrays with a leading simulation axis, as `mujoco.batch.Batch`'s bound
fields are, and has a front end for one `MjData`, so that the same object (and the same
arithmetic, hence the same bits) serves the batched rollout and a plain gymnasium loop:

    leg = IndependentLeg(env.unwrapped.model, th_r, th_l, lope_sigma)
    obs, _ = env.reset(seed=seed); leg.reset(env.unwrapped.data)
    ... obs, r, term, trunc, _ = env.step(action); leg.step(env.unwrapped.data) ...
    fitness = leg.value()

Only elementwise IEEE arithmetic, `math.exp` and (for the gym reward's control cost, as
gymnasium computes it) a row-wise `np.sum` of six numbers are used: numpy's SIMD
transcendental functions may round differently depending on the array's length, and a
reward must not depend on how many simulations were computed with it.
"""
from __future__ import annotations

import math

import mujoco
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
        self._hip = jid("thigh_joint")
        self._knees = [jid("leg_joint"), jid("leg_left_joint")]
        self._feet = [gid("foot_geom"), gid("foot_left_geom")]  # right, left
        floor = gid("floor")
        if min([self._hip, floor] + self._knees + self._feet) < 0:
            raise ValueError("not a Walker2d model: missing thigh/leg joints, foot geoms or "
                             "floor")
        if (model.geom_type[floor] != mujoco.mjtGeom.mjGEOM_PLANE or
                model.geom_pos[floor].any() or model.geom_margin[self._feet + [floor]].any()):
            raise ValueError("the foot contact test assumes a level floor plane at z = 0 "
                             "and zero margins")
        self._radius = model.geom_size[self._feet, 0].copy()
        self._half = model.geom_size[self._feet, 1].copy()
        # columns of the per-simulation rows of xanchor [njnt * 3], geom_xpos [ngeom * 3]
        # and geom_xmat [ngeom * 9]: one gather each per step
        self._heights = [3 * j + 2 for j in [self._hip] + self._knees]   # hip, knees z
        self._foot_xz = [3 * g + c for g in self._feet for c in (0, 2)]   # rx, rz, lx, lz
        self._foot_axis = [9 * g + 8 for g in self._feet]                # capsule axis z
        self.th_r, self.th_l = th_r, th_l
        self._two_var = 2.0 * lope_sigma * lope_sigma
        self.left, self.right, self._x = np.zeros(n), np.zeros(n), np.zeros(n)

    # ------------------------------------------------------------------ many simulations
    def reset_many(self, ids, qpos: np.ndarray) -> None:
        """Start the episodes of simulations `ids`; qpos is [n, nq], all simulations."""
        self.left[ids] = 0.0
        self.right[ids] = 0.0
        self._x[ids] = qpos[ids, 0]

    def step_many(self, qpos: np.ndarray, xanchor: np.ndarray, geom_xpos: np.ndarray,
                  geom_xmat: np.ndarray) -> None:
        """Credit one control step to every simulation (arrays [n, ...] as MjData's)."""
        delta = qpos[:, 0] - self._x
        self._x[:] = qpos[:, 0]
        forward = np.flatnonzero(delta > 0.0)
        if not len(forward):      # no torso advanced: nothing to credit (falls, mostly)
            return
        n = len(qpos)
        heights = xanchor.reshape(n, -1)[forward[:, None], self._heights]   # [m, 3]
        feet = geom_xpos.reshape(n, -1)[forward[:, None], self._foot_xz]    # [m, 4]
        axis = geom_xmat.reshape(n, -1)[forward[:, None], self._foot_axis]  # [m, 2]
        hip = heights[:, :1]
        low = (heights[:, 1:] < hip).all(1) & (feet[:, 1::2] < hip).all(1)
        ok = low & self._on_floor(feet[:, 1::2], axis).any(1)
        idx = forward[ok]
        if not len(idx):
            return
        right_x, left_x = feet[ok, 0], feet[ok, 2]
        lope = np.abs(left_x - right_x)
        err = lope - self.th_l
        expo = -(err * err) / self._two_var
        weight = np.fromiter(map(math.exp, expo.tolist()), np.float64, len(expo))
        r = lope * weight * np.minimum(delta[idx], self.th_r)
        front = left_x > right_x
        self.left[idx[front]] += r[front]
        self.right[idx[~front]] += r[~front]

    def _on_floor(self, foot_z: np.ndarray, axis_z: np.ndarray) -> np.ndarray:
        """MuJoCo's plane-capsule test (mjc_PlaneCapsule, zero margins, the floor at z = 0):
        a contact when an end sphere's centre, z +- axis_z * half-length, is at most a
        radius high; the lower one is z - |axis_z * half-length|, exactly."""
        return ~(foot_z - np.abs(axis_z * self._half) > self._radius)

    def feet_on_floor(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray) -> np.ndarray:
        """[n, 2] (right, left): would MuJoCo make a contact between the foot and the
        floor?"""
        return self._on_floor(geom_xpos[:, self._feet, 2], geom_xmat[:, self._feet, 8])

    def values(self) -> np.ndarray:
        """R = L_l + L_r - |L_l - L_r| of every simulation."""
        return self.left + self.right - np.abs(self.left - self.right)

    # ------------------------------------------------------------------ one simulation
    def reset(self, data: mujoco.MjData) -> None:
        self.reset_many([0], data.qpos[None])

    def step(self, data: mujoco.MjData) -> None:
        self.step_many(data.qpos[None], data.xanchor[None], data.geom_xpos[None],
                       data.geom_xmat[None])

    def value(self) -> float:
        return float(self.values()[0])


class GymReward:
    """Walker2d-v5's reward and health check for many simulations, in gymnasium's order of
    operations (gymnasium/envs/mujoco/walker2d_v5.py, default weights), so that a batched
    rollout's return equals the environment's bit for bit:

        (forward_weight * ((x_after - x_before) / dt) + healthy * healthy_reward)
            - ctrl_cost_weight * sum(action ** 2)

    with the sum of squares taken by `np.sum` row by row, as gymnasium takes it of one
    action (tested equal on many rows: for so few elements numpy adds them in order).
    """

    FORWARD_WEIGHT, CTRL_COST_WEIGHT, HEALTHY_REWARD = 1.0, 1e-3, 1.0

    def __init__(self, dt: float, healthy_z: tuple[float, float],
                 healthy_angle: tuple[float, float]):
        self.dt = dt
        self._low = np.array([healthy_z[0], healthy_angle[0]])
        self._high = np.array([healthy_z[1], healthy_angle[1]])

    def healthy(self, qpos: np.ndarray) -> np.ndarray:
        """min_z < z < max_z and min_angle < angle < max_angle, (z, angle) = qpos[1:3]."""
        z_angle = qpos[:, 1:3]
        return ((self._low < z_angle) & (z_angle < self._high)).all(1)

    def __call__(self, x_before: np.ndarray, qpos: np.ndarray, action: np.ndarray,
                 healthy: np.ndarray) -> np.ndarray:
        forward = self.FORWARD_WEIGHT * ((qpos[:, 0] - x_before) / self.dt)
        rewards = forward + healthy * self.HEALTHY_REWARD
        # gymnasium: np.sum(np.square(action)) of one action; the same reduction per row
        return rewards - self.CTRL_COST_WEIGHT * np.square(action).sum(1)
