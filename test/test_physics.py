"""The lean physics the batched evaluator runs: the same trajectories as gymnasium's own
configuration, bit for bit, with MuJoCo's timers silenced and island discovery off."""
import subprocess
import sys
import textwrap

import mujoco
import numpy as np

from eneat_ros.sim.physics import lean_model
from eneat_ros.sim.rollout import make_env
from eneat_ros.sim.config import EpisodeConfig

ISLAND = int(mujoco.mjtDisableBit.mjDSBL_ISLAND)


def trajectory(model, seed, steps=1500):
    """qpos and qvel after each control step under random controls (falls, contacts, a
    walker on the floor, as early evolution has), and how many of the steps solved a
    constraint problem: contacts in one island, or contacts with islands off."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    data.qpos[:] += rng.uniform(-5e-3, 5e-3, model.nq)
    out = np.empty((steps, model.nq + model.nv))
    constrained = 0
    for i in range(steps):
        data.ctrl[:] = rng.uniform(-1.0, 1.0, model.nu)
        mujoco.mj_step(model, data, nstep=4)
        out[i, :model.nq], out[i, model.nq:] = data.qpos, data.qvel
        constrained += data.ncon > 0 and data.nisland == (0 if model.opt.disableflags & ISLAND
                                                          else 1)
    return out, constrained


def test_walker_without_island_discovery_steps_bit_for_bit_alike():
    env = make_env(EpisodeConfig())
    model = env.unwrapped.model
    lean = lean_model(model)
    assert lean.opt.disableflags & ISLAND and not model.opt.disableflags & ISLAND
    for seed in range(4):
        want, want_constrained = trajectory(model, seed)
        got, got_constrained = trajectory(lean, seed)
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64)), seed
        # worth something only if the solver ran: contacts in most steps, one island each
        assert got_constrained == want_constrained > len(want) // 2, seed
    env.close()


def test_a_model_of_several_trees_keeps_island_discovery():
    two_boxes = mujoco.MjModel.from_xml_string("""
        <mujoco><worldbody><geom type="plane" size="5 5 .1"/>
          <body pos="0 0 1"><freejoint/><geom type="box" size=".1 .1 .1"/></body>
          <body pos="1 0 1"><freejoint/><geom type="box" size=".1 .1 .1"/></body>
        </worldbody></mujoco>""")
    assert two_boxes.ntree == 2
    assert not lean_model(two_boxes).opt.disableflags & ISLAND


TIMERS = textwrap.dedent("""
    import ctypes, mujoco, numpy as np
    from eneat_ros.sim.physics import silence_timers
    from eneat_ros.sim.rollout import make_env
    from eneat_ros.sim.config import EpisodeConfig
    model = make_env(EpisodeConfig()).unwrapped.model

    def run():
        data = mujoco.MjData(model)
        rng = np.random.default_rng(3)
        out = []
        for _ in range(800):
            data.ctrl[:] = rng.uniform(-1, 1, model.nu)
            mujoco.mj_step(model, data, nstep=4)
            out.append(np.concatenate([data.qpos, data.qvel]))
        return np.array(out), data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration

    if "{mode}" == "foreign":
        keep = ctypes.CFUNCTYPE(ctypes.c_double)(lambda: 1.0)
        mujoco.set_mjcb_time(keep)
        assert silence_timers() is False and mujoco.get_mjcb_time() is keep
        print("left alone")
    else:
        timed, duration = run()
        assert duration > 0, duration          # the timers ran: the comparison means something
        assert silence_timers() and silence_timers()      # idempotent
        silent, silenced = run()
        assert silenced == 0.0, silenced
        assert np.array_equal(timed.view(np.uint64), silent.view(np.uint64))
        print("same trajectory")
""")


def run_fresh(mode):
    """In a fresh interpreter: mjcb_time is process-wide and cannot be taken back."""
    done = subprocess.run([sys.executable, "-c", TIMERS.replace("{mode}", mode)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_silenced_timers_read_zero_and_change_no_trajectory():
    assert run_fresh("own") == "same trajectory"


def test_a_timer_callback_already_installed_is_left_alone():
    assert run_fresh("foreign") == "left alone"
